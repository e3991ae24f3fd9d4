use godot::classes::mesh::PrimitiveType;
use godot::classes::multi_mesh::TransformFormat;
use godot::classes::rendering_server::ArrayType;
use godot::classes::{
    ArrayMesh, Engine, Gradient, INode2D, Mesh, MultiMesh, Node2D, RenderingServer, Shader, ShaderMaterial,
};
use godot::prelude::*;
use sph_core::{FluidParams, Space2};

use super::common::{
    default_gradient, fluid_node_api, gradient_table, mass_scale, particle_multimesh, FluidNode, NeighbourSearchMode,
    RenderMode,
};
use super::parameters::FluidParameters2D;
use super::scene_colliders::SceneColliders2D;
use super::spawner::ParticleSpawner2D;
use super::surface_2d::{FieldLayout, SurfaceLayer, SurfaceMaterials, MAX_FIELD_TEXELS};
use super::validate::Validator;
use crate::sim::driver::{Canvas, Driver, Settings};
use crate::sim::{Backend, RenderSettings};

/// The editor previews the spawned particles only up to this many (past it, only the regions).
const PREVIEW_MAX_PARTICLES: u64 = 20_000;

/// The canvas item that draws the particles: a child of the node's own, so it follows the
/// node's transform, visibility, modulate and z-index, with a material of its own (the disc cut)
/// that leaves the node's `material` property to the user.
struct ParticleLayer {
    item: Rid,
    material: Option<Rid>,
}

impl ParticleLayer {
    fn new(parent: Rid, multimesh: &Gd<MultiMesh>, material: Option<Rid>) -> Self {
        let mut rs = RenderingServer::singleton();
        let item = rs.canvas_item_create();
        rs.canvas_item_set_parent(item, parent);
        match material {
            Some(material) => rs.canvas_item_set_material(item, material),
            None => rs.canvas_item_set_use_parent_material(item, true),
        }
        rs.canvas_item_add_multimesh(item, multimesh.get_rid());
        ParticleLayer { item, material }
    }
}

impl Drop for ParticleLayer {
    fn drop(&mut self) {
        RenderingServer::singleton().free_rid(self.item);
    }
}

/// How the particles are drawn: one of the two `render_mode`s, each freeing its RIDs on drop.
enum Layer {
    Particles(ParticleLayer),
    Surface(SurfaceLayer),
}

/// What a layer is built from: the render mode with what it needs.
enum Look {
    /// With the disc material, or none for the node's own.
    Particles(Option<Rid>),
    /// With the field's layout, the node's viewport and the node's materials.
    Surface(FieldLayout, Rid, SurfaceMaterials),
}

impl Look {
    fn build(&self, parent: Rid, multimesh: &Gd<MultiMesh>) -> Layer {
        match self {
            Look::Particles(material) => Layer::Particles(ParticleLayer::new(parent, multimesh, *material)),
            Look::Surface(layout, viewport, materials) => {
                Layer::Surface(SurfaceLayer::new(parent, *viewport, multimesh, materials, *layout))
            }
        }
    }

    /// Whether `layer` already draws this look.
    fn drawn_by(&self, layer: &Layer) -> bool {
        match (self, layer) {
            (Look::Particles(material), Layer::Particles(l)) => l.material == *material,
            (Look::Surface(layout, ..), Layer::Surface(l)) => l.layout == *layout,
            _ => false,
        }
    }
}

/// What draws a running simulation (the layer first: the canvas must forget the MultiMesh
/// before it is freed).
struct Drawing {
    layer: Layer,
    multimesh: Gd<MultiMesh>,
}

/// The node's side of [`Canvas`]: where and with what the particles are drawn.
struct Canvas2D<'a> {
    drawing: &'a mut Option<Drawing>,
    target: CanvasTarget,
}

impl Canvas for Canvas2D<'_> {
    fn show(&mut self, count: usize, render: &RenderSettings) -> Rid {
        let t = &self.target;
        let b = t.bounds.grow(render.particle_size.max(1.0));
        let bounds = Aabb::new(
            Vector3::new(b.position.x, b.position.y, -1.0),
            Vector3::new(b.size.x, b.size.y, 2.0),
        );
        let multimesh = particle_multimesh(TransformFormat::TRANSFORM_2D, &t.mesh, count, bounds);
        let layer = t.look.build(t.parent, &multimesh);
        let rid = multimesh.get_rid();
        *self.drawing = Some(Drawing { layer, multimesh });
        rid
    }

    fn hide(&mut self) {
        *self.drawing = None;
    }
}

/// A 2D SPH particle fluid (density and near density, pressure and near pressure, viscosity and
/// gravity) simulated in compute shaders and drawn as one MultiMesh, or in `SURFACE` mode as a
/// body of water built from it, with no GPU-to-CPU copy per frame. Drop it in a scene, press
/// play.
/// Lengths are in this node's local units (pixels at scale 1), times in seconds.
#[derive(GodotClass)]
#[class(tool, base = Node2D)]
pub struct FluidSimulation2D {
    /// Physical parameters (a resource: save presets as .tres; `realtime`, `water`, `seed` and
    /// `viscous` ship in addons/sph_fluid/presets/). Changes apply live. Empty until the node
    /// enters the tree, which then gives it the realtime preset (water with the large-step
    /// position-based solver); `water` is the force-based, many-substep reference.
    #[export]
    parameters: Option<Gd<FluidParameters2D>>,

    /// Where particles start. Changing it while running restarts the simulation. Empty until
    /// the node enters the tree, which then gives it a default column of water.
    #[export_group(name = "Spawn")]
    #[export]
    spawner: Option<Gd<ParticleSpawner2D>>,

    /// The tank (px, local coordinates): particles bounce off its walls.
    #[export_group(name = "Bounds")]
    #[export]
    bounds: Rect2,
    /// Draw the tank's outline (and, in the editor, the spawn regions and particles to come).
    #[export]
    show_bounds: bool,

    /// Neighbour search: Hash (O(N)) or BruteForce (O(N^2), the baseline).
    #[export_group(name = "Simulation")]
    #[export]
    neighbour_search: NeighbourSearchMode,
    /// Stops stepping; drawing and readback go on.
    #[export]
    paused: bool,
    /// Run the f64 CPU reference solver instead of the GPU (also the automatic fallback where
    /// there is no RenderingDevice). Takes effect on `reset()`.
    #[export]
    force_cpu: bool,
    /// GPU timestamps around every pass of one step per frame, read by `get_pass_times()`: for
    /// profiling (it adds a timestamp per pass; off by default).
    #[export]
    profile_passes: bool,
    /// The frame budget, in ticks: at most this many physics ticks (1 to 8) are simulated per
    /// rendered frame. When a frame is late, Godot runs several physics ticks before the next
    /// draw; past the budget the node skips them, so the fluid runs slower than real time
    /// instead of making every following frame slower still (one warning says so).
    #[export_group(name = "Frame budget")]
    #[export(range = (1.0, 8.0, 1.0))]
    max_ticks_per_frame: i32,
    /// The frame budget, in time (ms of simulation per rendered frame, 0.1 to 1000): a tick
    /// past the first of a rendered frame runs only while the ticks so far, at the measured
    /// cost of one (`get_step_ms()` times its substeps), fit in it. The first tick always
    /// runs.
    #[export(range = (0.1, 1000.0, 0.1, suffix = "ms"))]
    frame_budget_ms: f64,

    /// Physics layers whose bodies the fluid flows around: every StaticBody2D, AnimatableBody2D,
    /// CharacterBody2D and RigidBody2D in this node's world whose collision_layer shares a bit
    /// with this mask, through its enabled CollisionShape2D and CollisionPolygon2D children
    /// (at most 256 shapes with 8192 polygon vertices in all). 0 turns colliders off, and
    /// then they cost nothing.
    #[export_group(name = "Colliders")]
    #[export(flags_2d_physics)]
    collision_mask: u32,
    /// The fluid pushes the RigidBody2D bodies it touches (buoyancy, drag), a few frames late;
    /// off, every body is a fixed obstacle that moves the fluid but is not moved by it.
    /// Static, animatable, character and frozen bodies are never pushed.
    #[export]
    two_way_coupling: bool,
    /// What the fluid at rest weighs for the bodies it pushes (Godot mass units per px², 1e-9 to
    /// 1000): a body of mass M and area A floats when M < water_density A, sunk to the depth
    /// where it displaces M / water_density. 0.001 is water at 100 px per metre in a layer
    /// 1 cm deep, with masses in kg.
    #[export(range = (0.000000001, 1000.0, 0.000001, exp, suffix = "per px²"))]
    water_density: f64,

    /// Point (px, local) the user pushes or pulls the fluid at.
    #[export_group(name = "Interaction")]
    #[export]
    interaction_point: Vector2,
    /// Pull towards `interaction_point` (px/s^2 at its centre; negative pushes, 0 is off).
    /// Range -1e6 to 1e6.
    #[export(range = (-1000000.0, 1000000.0, 1.0, suffix = "px/s²"))]
    interaction_strength: f64,
    /// Reach of the interaction (px, 0 to 10000).
    #[export(range = (0.0, 10000.0, 0.1, suffix = "px"))]
    interaction_radius: f64,

    /// How the fluid is drawn: `PARTICLES` (0) draws each particle (`particle_size`, `mesh`);
    /// `SURFACE` (1) draws one body of water: every particle adds a soft blob (two particle
    /// spacings wide) into a field over the tank, and the field is thresholded with a smooth
    /// edge and a lighter rim, in the speed colours of `gradient` (its alpha is not used). Both
    /// run on the GPU with no readback, and switch live.
    #[export_group(name = "Rendering")]
    #[export]
    render_mode: RenderMode,
    /// SURFACE's field resolution (texels per px, 0.05 to 2; each side capped at 4096 texels):
    /// lower is faster and softer (the blobs are added into fewer texels, and the edge is
    /// interpolated between them).
    #[export(range = (0.05, 2.0, 0.01))]
    surface_resolution_scale: f64,
    /// Drawn radius of a particle (px, 0 to 100) in PARTICLES mode.
    #[export(range = (0.0, 100.0, 0.01, suffix = "px"))]
    particle_size: f64,
    /// Speed (px/s, 0.001 to 1e6) at the end of `gradient`; slower particles take colours
    /// from its start.
    #[export(range = (0.001, 1000000.0, 0.1, exp, suffix = "px/s"))]
    speed_range: f64,
    /// Colour by speed, from still (offset 0) to `speed_range` (offset 1); blue to red when
    /// empty (and given on entering the tree).
    #[export]
    gradient: Option<Gd<Gradient>>,
    /// Mesh of one particle, scaled by `particle_size`; empty draws a disc (one quad per particle,
    /// the disc cut in its fragment shader). A mesh of your own is drawn with the node's
    /// `material`, as is the disc when the node has a material.
    #[export]
    mesh: Option<Gd<Mesh>>,

    driver: Driver<Space2>,
    scene_colliders: SceneColliders2D,
    drawing: Option<Drawing>,
    quad: Option<Gd<ArrayMesh>>,
    disc_material: Option<Gd<ShaderMaterial>>,
    surface_materials: Option<SurfaceMaterials>,
    base: Base<Node2D>,
}

#[godot_api]
impl INode2D for FluidSimulation2D {
    fn init(base: Base<Node2D>) -> Self {
        FluidSimulation2D {
            // Filled in on entering the tree: an object as a class default makes Godot warn
            // whenever a scene holding the node is packed.
            parameters: None,
            spawner: None,
            bounds: Rect2::new(Vector2::ZERO, Vector2::new(800.0, 500.0)),
            show_bounds: true,
            neighbour_search: NeighbourSearchMode::Hash,
            paused: false,
            force_cpu: false,
            profile_passes: false,
            max_ticks_per_frame: 4,
            frame_budget_ms: 25.0,
            collision_mask: 1,
            two_way_coupling: true,
            water_density: 0.001,
            interaction_point: Vector2::ZERO,
            interaction_strength: 0.0,
            interaction_radius: 100.0,
            particle_size: 3.0,
            speed_range: 600.0,
            gradient: None,
            mesh: None,
            render_mode: RenderMode::Particles,
            surface_resolution_scale: 0.5,
            driver: Driver::new("FluidSimulation2D"),
            scene_colliders: SceneColliders2D::default(),
            drawing: None,
            quad: None,
            disc_material: None,
            surface_materials: None,
            base,
        }
    }

    fn process(&mut self, _delta: f64) {
        if Engine::singleton().is_editor_hint() {
            // The editor preview follows every inspector edit.
            self.base_mut().queue_redraw();
            return;
        }
        // Here, not in the physics tick: a paused node switches mode too.
        self.restyle();
    }

    fn physics_process(&mut self, delta: f64) {
        if Engine::singleton().is_editor_hint() || self.paused {
            return;
        }
        self.physics_tick(delta, self.max_ticks_per_frame, self.frame_budget_ms);
    }

    fn enter_tree(&mut self) {
        // A node added without resources gets the realtime preset and a default spawner, in the
        // editor too, so its inspector shows what it will simulate.
        self.parameters
            .get_or_insert_with(|| FluidParameters2D::from_params(&FluidParams::<Space2>::realtime()));
        self.spawner.get_or_insert_with(ParticleSpawner2D::new_gd);
        self.gradient.get_or_insert_with(default_gradient);
    }

    fn exit_tree(&mut self) {
        self.stop();
    }

    fn draw(&mut self) {
        let editor = Engine::singleton().is_editor_hint();
        if !self.show_bounds {
            return;
        }
        let bounds = self.bounds.abs();
        self.base_mut()
            .draw_rect_ex(bounds, Color::from_rgba(0.8, 0.85, 0.9, 0.9))
            .filled(false)
            .width(2.0)
            .done();
        if editor {
            self.draw_spawn_preview();
        }
    }
}

fluid_node_api!(FluidSimulation2D);

#[godot_api]
impl FluidSimulation2D {
    /// `render_mode`: each particle drawn on its own.
    #[constant]
    const PARTICLES: i32 = RenderMode::Particles as i32;
    /// `render_mode`: one body of water.
    #[constant]
    const SURFACE: i32 = RenderMode::Surface as i32;

    /// Positions (px, local) by particle id. Reads the GPU back: call it when needed, not every
    /// frame.
    #[func]
    fn get_positions(&self) -> PackedVector2Array {
        self.read(|b| b.positions())
    }

    /// Velocities (px/s) by particle id. Reads the GPU back.
    #[func]
    fn get_velocities(&self) -> PackedVector2Array {
        self.read(|b| b.velocities())
    }
}

impl FluidNode for FluidSimulation2D {
    type Space = Space2;
    const CLASS: &'static str = "FluidSimulation2D";

    fn driver(&self) -> &Driver<Space2> {
        &self.driver
    }

    fn with_driver(&mut self, f: impl FnOnce(&mut Driver<Space2>, &Settings<Space2>, &mut dyn Canvas)) {
        let settings = self.settings();
        let target = self.canvas(settings.params.particle_spacing as f32);
        f(&mut self.driver, &settings, &mut target.with(&mut self.drawing));
    }

    fn multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.drawing.as_ref().map(|d| d.multimesh.clone())
    }

    fn force_cpu(&self) -> bool {
        self.force_cpu
    }

    fn push_bodies(&mut self) {
        let pushes = self.driver.take_body_pushes();
        if !pushes.is_empty() {
            let fluid = self.to_gd().upcast::<Node2D>();
            self.scene_colliders.apply_pushes(&fluid, pushes);
        }
    }
}

/// Where and how the particles are drawn, before it is tied to the node's drawing slot.
struct CanvasTarget {
    parent: Rid,
    mesh: Gd<Mesh>,
    look: Look,
    bounds: Rect2,
}

impl CanvasTarget {
    fn with(self, drawing: &mut Option<Drawing>) -> Canvas2D<'_> {
        Canvas2D { drawing, target: self }
    }
}

impl FluidSimulation2D {
    fn read(&self, f: impl Fn(&dyn Backend<Space2>) -> Vec<glam::DVec2>) -> PackedVector2Array {
        let Some(backend) = self.driver.backend() else {
            return PackedVector2Array::new();
        };
        f(backend)
            .iter()
            .map(|v| Vector2::new(v.x as f32, v.y as f32))
            .collect()
    }

    fn warn_all(&mut self, messages: Vec<String>) {
        for m in messages {
            self.driver.warn_once(m);
        }
    }

    /// Validated physics, spawn and drawing settings; each new complaint is reported once.
    fn settings(&mut self) -> Settings<Space2> {
        let name = self.base().get_name().to_string();
        self.driver.set_name(name);
        let mut params = FluidParams::<Space2>::water();
        let mut v = Validator::new("FluidParameters2D");
        match &self.parameters {
            Some(p) => FluidParameters2D::to_core(p, &mut params, &mut v),
            None => v
                .messages
                .push("FluidSimulation2D.parameters is empty: using the water preset".into()),
        }
        let mut messages = std::mem::take(&mut v.messages);
        let mut v = Validator::new("ParticleSpawner2D");
        let spawn = match &self.spawner {
            Some(s) => s.bind().spec(&mut v, params.particle_spacing),
            None => ParticleSpawner2D::new_gd().bind().spec(&mut v, params.particle_spacing),
        };
        messages.append(&mut v.messages);
        let mut v = Validator::new("FluidSimulation2D");
        let corner = v.check_vector("bounds.position", self.bounds.position, Vector2::ZERO);
        let size = v.check_vector("bounds.size", self.bounds.size, Vector2::new(800.0, 500.0));
        let bounds = Rect2::new(corner, size).abs();
        params.bounds_min = glam::DVec2::new(bounds.position.x as f64, bounds.position.y as f64);
        params.bounds_max = glam::DVec2::new(bounds.end().x as f64, bounds.end().y as f64);
        let point = v.check_vector("interaction_point", self.interaction_point, Vector2::ZERO);
        params.interaction_point = glam::DVec2::new(point.x as f64, point.y as f64);
        params.interaction_strength = v.check("interaction_strength", self.interaction_strength, 0.0);
        params.interaction_radius = v.check("interaction_radius", self.interaction_radius, 0.0);
        let render = RenderSettings {
            particle_size: v.check("particle_size", self.particle_size, 3.0) as f32,
            speed_range: v.check("speed_range", self.speed_range, 600.0) as f32,
        };
        let push_scale = mass_scale(v.check("water_density", self.water_density, 0.001), &params);
        messages.append(&mut v.messages);
        let fluid = self.to_gd().upcast::<Node2D>();
        let found = self
            .scene_colliders
            .gather(&fluid, self.collision_mask, self.two_way_coupling, push_scale);
        messages.extend(found.messages.into_iter().map(|m| format!("FluidSimulation2D: {m}")));
        self.warn_all(messages);
        Settings {
            params,
            spawn,
            render,
            gradient: gradient_table(self.gradient.as_ref()),
            search: self.neighbour_search.into(),
            force_cpu: self.force_cpu,
            profile_passes: self.profile_passes,
            colliders: found.colliders,
        }
    }

    /// Where and how the particles are drawn now, for particles `spacing` apart.
    fn canvas(&mut self, spacing: f32) -> CanvasTarget {
        let mut v = Validator::new("FluidSimulation2D");
        let look = match self.render_mode {
            RenderMode::Particles => Look::Particles(self.particle_material()),
            RenderMode::Surface => {
                let scale = v.check("surface_resolution_scale", self.surface_resolution_scale, 0.5);
                let (layout, capped) = FieldLayout::new(self.bounds.abs(), spacing, scale as f32);
                if capped {
                    v.messages.push(format!(
                        "FluidSimulation2D.surface_resolution_scale = {scale} over bounds {} asks for \
                         more than {MAX_FIELD_TEXELS} texels a side: the field is capped at {}",
                        self.bounds, layout.texels
                    ));
                }
                let viewport = self
                    .base()
                    .get_viewport()
                    .map_or(Rid::Invalid, |v| v.get_viewport_rid());
                let materials = self.surface_materials.get_or_insert_with(SurfaceMaterials::new);
                Look::Surface(layout, viewport, materials.clone())
            }
        };
        self.warn_all(v.messages);
        CanvasTarget {
            parent: self.base().get_canvas_item(),
            mesh: self.particle_mesh(),
            look,
            bounds: self.bounds.abs(),
        }
    }

    /// Rebuilds the drawing's layer when `render_mode`, the field's layout or the particles'
    /// material changed; the MultiMesh, which the simulation writes, stays. A hidden node's
    /// surface field is not rendered.
    fn restyle(&mut self) {
        if self.drawing.is_none() {
            return;
        }
        let spacing = self.spacing();
        let target = self.canvas(spacing as f32);
        let visible = self.base().is_visible_in_tree();
        let Some(drawing) = &mut self.drawing else {
            return;
        };
        if !target.look.drawn_by(&drawing.layer) {
            drawing.multimesh.set_mesh(&target.mesh);
            drawing.layer = target.look.build(target.parent, &drawing.multimesh);
        }
        if let Layer::Surface(surface) = &mut drawing.layer {
            surface.set_active(visible);
        }
    }

    /// The particle spacing of `parameters` (the spacing the rest density assumes), validated
    /// silently: `settings()` reports its problems.
    fn spacing(&self) -> f64 {
        let mut params = FluidParams::<Space2>::water();
        if let Some(p) = &self.parameters {
            FluidParameters2D::to_core(p, &mut params, &mut Validator::new("FluidParameters2D"));
        }
        params.particle_spacing
    }

    /// The mesh of one particle: the node's, or the quad (always in SURFACE mode, whose blobs
    /// are drawn on it).
    fn particle_mesh(&mut self) -> Gd<Mesh> {
        if let (Some(mesh), RenderMode::Particles) = (&self.mesh, self.render_mode) {
            return mesh.clone();
        }
        self.quad.get_or_insert_with(unit_quad).clone().upcast()
    }

    /// The disc material for the default quad, or none (the node's material applies) for a
    /// mesh of the user's or when the node has a material.
    fn particle_material(&mut self) -> Option<Rid> {
        if self.mesh.is_some() || self.base().get_material().is_some() {
            return None;
        }
        Some(self.disc_material.get_or_insert_with(disc_material).get_rid())
    }

    fn stop(&mut self) {
        let target = self.canvas(self.spacing() as f32);
        self.driver.stop(&mut target.with(&mut self.drawing));
    }

    fn draw_spawn_preview(&mut self) {
        let Some(spawner) = self.spawner.clone() else {
            return;
        };
        let spec = spawner
            .bind()
            .spec(&mut Validator::new("ParticleSpawner2D"), self.spacing());
        for region in &spec.regions {
            let rect = Rect2::new(
                Vector2::new(region.min.x as f32, region.min.y as f32),
                Vector2::new(
                    (region.max.x - region.min.x) as f32,
                    (region.max.y - region.min.y) as f32,
                ),
            );
            self.base_mut().draw_rect(rect, Color::from_rgba(0.2, 0.5, 1.0, 0.15));
        }
        // A preview of where the particles start, while it stays cheap to draw: the count is
        // known before anything is spawned (a tiny spacing over a big region asks for billions).
        if spec.count() > PREVIEW_MAX_PARTICLES {
            return;
        }
        let data = spec.spawn();
        let radius = (self.particle_size as f32).max(0.5);
        let colour = Color::from_rgba(0.3, 0.6, 1.0, 0.8);
        for p in &data.positions {
            self.base_mut()
                .draw_circle(Vector2::new(p.x as f32, p.y as f32), radius, colour);
        }
    }
}

/// A square from -1 to 1 (two triangles) with UVs from 0 to 1: the disc material cuts the unit
/// disc out of it, six vertices a particle instead of a polygon's dozens.
fn unit_quad() -> Gd<ArrayMesh> {
    let corners = [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
    ];
    let vertices: PackedVector2Array = corners.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
    let uvs: PackedVector2Array = corners
        .iter()
        .map(|&(x, y)| Vector2::new((x + 1.0) * 0.5, (y + 1.0) * 0.5))
        .collect();
    let mut arrays = VarArray::new();
    arrays.resize(ArrayType::MAX.ord() as usize, &Variant::nil());
    arrays.set(ArrayType::VERTEX.ord() as usize, &vertices.to_variant());
    arrays.set(ArrayType::TEX_UV.ord() as usize, &uvs.to_variant());
    let mut mesh = ArrayMesh::new_gd();
    mesh.add_surface_from_arrays(PrimitiveType::TRIANGLES, &arrays);
    mesh
}

/// Cuts the unit disc out of the quad, with an edge about a pixel wide for anti-aliasing; the
/// colour is the instance's (speed) colour.
const DISC_SHADER: &str = "shader_type canvas_item;

void fragment() {
    float r = length(UV * 2.0 - 1.0);
    float edge = max(fwidth(r), 1e-4);
    float coverage = clamp((1.0 - r) / edge + 0.5, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    COLOR.a *= coverage;
}
";

fn disc_material() -> Gd<ShaderMaterial> {
    let mut shader = Shader::new_gd();
    shader.set_code(DISC_SHADER);
    let mut material = ShaderMaterial::new_gd();
    material.set_shader(&shader);
    material
}
