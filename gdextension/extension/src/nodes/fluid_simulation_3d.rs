use godot::classes::base_material_3d::{Flags, ShadingMode, Transparency};
use godot::classes::geometry_instance_3d::ShadowCastingSetting;
use godot::classes::mesh::PrimitiveType;
use godot::classes::multi_mesh::TransformFormat;
use godot::classes::node::InternalMode;
use godot::classes::{
    Engine, Gradient, INode3D, ImmediateMesh, Material, Mesh, MeshInstance3D, MultiMesh, MultiMeshInstance3D, Node3D,
    QuadMesh, RenderingServer, Shader, ShaderMaterial, StandardMaterial3D, Texture2Drd,
};
use godot::prelude::*;
use sph_core::{FluidParams, Space3, SpawnSpec};

use super::common::{
    default_gradient, fluid_node_api, gradient_table, mass_scale, particle_multimesh, FluidNode, NeighbourSearchMode,
    RenderMode,
};
use super::parameters::FluidParameters3D;
use super::scene_colliders::SceneColliders3D;
use super::spawner::ParticleSpawner3D;
use super::surface_3d::{ScreenSurface, SurfaceFrame};
use super::validate::Validator;
use crate::sim::driver::{Canvas, Driver, Settings};
use crate::sim::{Backend, RenderSettings};

/// The surface's spheres are at least this many particle spacings in radius.
const SURFACE_SPHERE_SPACINGS: f64 = 0.75;

/// The editor previews the spawned particles only up to this many (past it, only the regions).
const PREVIEW_MAX_PARTICLES: u64 = 20_000;

/// The node's side of [`Canvas`]: its internal MultiMeshInstance3D, which follows the node's
/// transform and visibility.
struct Canvas3D<'a> {
    instance: &'a mut Gd<MultiMeshInstance3D>,
    mesh: Gd<Mesh>,
    bounds: Aabb,
}

impl Canvas for Canvas3D<'_> {
    fn show(&mut self, count: usize, render: &RenderSettings) -> Rid {
        let bounds = self.bounds.grow(render.particle_size.max(0.01));
        let multimesh = particle_multimesh(TransformFormat::TRANSFORM_3D, &self.mesh, count, bounds);
        let rid = multimesh.get_rid();
        self.instance.set_multimesh(&multimesh);
        rid
    }

    fn hide(&mut self) {
        self.instance.set_multimesh(Gd::null_arg());
    }
}

/// A 3D SPH particle fluid simulated in compute shaders, the same pipeline as
/// `FluidSimulation2D` with the dimension as a parameter, and drawn as one MultiMesh of small
/// spheres coloured by speed (or in `SURFACE` mode as a screen-space water surface), written on
/// the GPU with no per-frame readback. Drop it in a scene, press play. Lengths are in this
/// node's local units (metres), times in seconds, y up.
#[derive(GodotClass)]
#[class(tool, base = Node3D)]
pub struct FluidSimulation3D {
    /// Physical parameters (a resource: save presets as .tres). Changes apply live. Empty until
    /// the node enters the tree, which then gives it the realtime preset (the position-based
    /// solver, two steps per frame); `FluidParameters3D.preset("water")` is the force-based,
    /// many-substep reference.
    #[export]
    parameters: Option<Gd<FluidParameters3D>>,

    /// Where particles start. Changing it while running restarts the simulation. Empty until
    /// the node enters the tree, which then gives it a default column of water.
    #[export_group(name = "Spawn")]
    #[export]
    spawner: Option<Gd<ParticleSpawner3D>>,

    /// The tank (m, local coordinates): particles bounce off its walls.
    #[export_group(name = "Bounds")]
    #[export]
    bounds: Aabb,
    /// Draw the tank's edges (and, in the editor, the spawn regions and particles to come).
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
    /// rendered frame; past it the fluid runs slower than real time instead of making every
    /// following frame slower still (one warning says so).
    #[export_group(name = "Frame budget")]
    #[export(range = (1.0, 8.0, 1.0))]
    max_ticks_per_frame: i32,
    /// The frame budget, in time (ms of simulation per rendered frame, 0.1 to 1000): a tick
    /// past the first of a rendered frame runs only while the ticks so far, at the measured
    /// cost of one, fit in it.
    #[export(range = (0.1, 1000.0, 0.1, suffix = "ms"))]
    frame_budget_ms: f64,

    /// Physics layers whose bodies the fluid flows around: every StaticBody3D, AnimatableBody3D,
    /// CharacterBody3D and RigidBody3D in this node's world whose collision_layer shares a bit
    /// with this mask, through its enabled CollisionShape3D children (box, sphere, capsule,
    /// cylinder, convex polygon, world boundary; at most 256 shapes with 8192 hull planes in
    /// all). 0 turns colliders off, and then they cost nothing.
    #[export_group(name = "Colliders")]
    #[export(flags_3d_physics)]
    collision_mask: u32,
    /// The fluid pushes the RigidBody3D bodies it touches (buoyancy, drag), a few frames late;
    /// off, every body is a fixed obstacle that moves the fluid but is not moved by it.
    /// Static, animatable, character and frozen bodies are never pushed.
    #[export]
    two_way_coupling: bool,
    /// What the fluid at rest weighs for the bodies it pushes (Godot mass units per m³, 1e-6 to
    /// 1e6): a body of mass M and volume V floats when M < water_density V, sunk until it
    /// displaces M / water_density. 1000 is water, with masses in kg.
    #[export(range = (0.000001, 1000000.0, 0.001, exp, suffix = "per m³"))]
    water_density: f64,

    /// Point (m, local) the user pushes or pulls the fluid at.
    #[export_group(name = "Interaction")]
    #[export]
    interaction_point: Vector3,
    /// Pull towards `interaction_point` (m/s^2 at its centre; negative pushes, 0 is off).
    /// Range -1e4 to 1e4.
    #[export(range = (-10000.0, 10000.0, 0.01, suffix = "m/s²"))]
    interaction_strength: f64,
    /// Reach of the interaction (m, 0 to 100).
    #[export(range = (0.0, 100.0, 0.001, suffix = "m"))]
    interaction_radius: f64,

    /// How the fluid is drawn: `PARTICLES` (0) draws each particle (`mesh`,
    /// `material_override`, `cast_shadows`); `SURFACE` (1) draws one body of water for the
    /// viewport's current camera, by screen-space fluid rendering: the particles as spheres of
    /// `particle_size` into per-pixel depth and thickness, the depth smoothed by a bilateral
    /// filter that keeps silhouettes, normals from it, the scene behind refracted and absorbed
    /// (Beer-Lambert) in the speed colours of `gradient`, and a Fresnel reflection with a
    /// highlight. GPU only, no readback; switches live (the CPU backend's particles are drawn
    /// the same way).
    #[export_group(name = "Rendering")]
    #[export]
    render_mode: RenderMode,
    /// SURFACE's resolution, as a share of the viewport's (0.1 to 1): lower is faster and
    /// blockier.
    #[export(range = (0.1, 1.0, 0.01))]
    surface_resolution_scale: f64,
    /// Drawn radius of a particle (m, 0 to 1). SURFACE draws spheres of at least 0.75 of the
    /// parameters' particle_spacing, so that a settled fluid leaves no holes.
    #[export(range = (0.0, 1.0, 0.0001, suffix = "m"))]
    particle_size: f64,
    /// Speed (m/s, 0.001 to 1e4) at the end of `gradient`; slower particles take colours from
    /// its start.
    #[export(range = (0.001, 10000.0, 0.001, exp, suffix = "m/s"))]
    speed_range: f64,
    /// Colour by speed, from still (offset 0) to `speed_range` (offset 1); blue to red when
    /// empty (and given on entering the tree).
    #[export]
    gradient: Option<Gd<Gradient>>,
    /// Mesh of one particle, scaled by `particle_size` (a unit-radius mesh is drawn at that
    /// radius); empty draws sphere impostors (a camera-facing quad shaded as a lit sphere,
    /// coloured by speed). A `SphereMesh` of radius 1 gives real spheres, at many times the
    /// triangles.
    #[export]
    mesh: Option<Gd<Mesh>>,
    /// Material for every particle instead of the mesh's own (the speed colour arrives as the
    /// vertex colour: enable `vertex_color_use_as_albedo` to see it).
    #[export]
    material_override: Option<Gd<Material>>,
    /// Particles cast shadows (where the renderer draws them).
    #[export]
    cast_shadows: bool,

    driver: Driver<Space3>,
    scene_colliders: SceneColliders3D,
    instance: Option<Gd<MultiMeshInstance3D>>,
    outline: Option<Gd<MeshInstance3D>>,
    /// What the outline was last drawn from, so that the editor rebuilds it only on a change.
    outline_of: Option<(Aabb, SpawnSpec<Space3>, bool)>,
    sphere: Option<Gd<Mesh>>,
    surface: Option<ScreenSurface>,
    /// Connected to RenderingServer's `frame_pre_draw` while in the tree (not in the editor).
    pre_draw: Option<Callable>,
    base: Base<Node3D>,
}

#[godot_api]
impl INode3D for FluidSimulation3D {
    fn init(base: Base<Node3D>) -> Self {
        FluidSimulation3D {
            parameters: None,
            spawner: None,
            bounds: Aabb::new(Vector3::ZERO, Vector3::new(1.6, 1.0, 0.6)),
            show_bounds: true,
            neighbour_search: NeighbourSearchMode::Hash,
            paused: false,
            force_cpu: false,
            profile_passes: false,
            max_ticks_per_frame: 4,
            frame_budget_ms: 25.0,
            collision_mask: 1,
            two_way_coupling: true,
            water_density: 1000.0,
            interaction_point: Vector3::ZERO,
            interaction_strength: 0.0,
            interaction_radius: 0.3,
            particle_size: 0.012,
            speed_range: 3.0,
            gradient: None,
            mesh: None,
            material_override: None,
            cast_shadows: true,
            render_mode: RenderMode::Particles,
            surface_resolution_scale: 1.0,
            surface: None,
            pre_draw: None,
            driver: Driver::new("FluidSimulation3D"),
            scene_colliders: SceneColliders3D::default(),
            instance: None,
            outline: None,
            outline_of: None,
            sphere: None,
            base,
        }
    }

    fn process(&mut self, _delta: f64) {
        self.update_outline();
        let material = self.material_override.clone();
        let shadows = if self.cast_shadows {
            ShadowCastingSetting::ON
        } else {
            ShadowCastingSetting::OFF
        };
        if let Some(instance) = &mut self.instance {
            if instance.get_material_override() != material {
                instance.set_material_override(material.as_ref());
            }
            if instance.get_cast_shadows_setting() != shadows {
                instance.set_cast_shadows_setting(shadows);
            }
        }
    }

    fn physics_process(&mut self, delta: f64) {
        if Engine::singleton().is_editor_hint() || self.paused {
            return;
        }
        self.physics_tick(delta, self.max_ticks_per_frame, self.frame_budget_ms);
    }

    fn enter_tree(&mut self) {
        self.parameters
            .get_or_insert_with(|| FluidParameters3D::from_params(&FluidParams::<Space3>::realtime()));
        self.spawner.get_or_insert_with(ParticleSpawner3D::new_gd);
        self.gradient.get_or_insert_with(default_gradient);
        self.ensure_children();
        if !Engine::singleton().is_editor_hint() {
            // SURFACE follows the camera where it is drawn: after every _process of the frame.
            let id = self.base().instance_id();
            let pre_draw = Callable::from_fn("sph_fluid_surface_pre_draw", move |_: &[&Variant]| {
                if let Ok(mut node) = Gd::<FluidSimulation3D>::try_from_instance_id(id) {
                    node.bind_mut().update_surface();
                }
            });
            RenderingServer::singleton().connect("frame_pre_draw", &pre_draw);
            self.pre_draw = Some(pre_draw);
        }
    }

    fn exit_tree(&mut self) {
        if let Some(pre_draw) = self.pre_draw.take() {
            RenderingServer::singleton().disconnect("frame_pre_draw", &pre_draw);
        }
        self.surface = None;
        let mesh = self.particle_mesh();
        let mut instance = self.ensure_children();
        self.driver.stop(&mut Canvas3D {
            instance: &mut instance,
            mesh,
            bounds: self.bounds.abs(),
        });
    }
}

fluid_node_api!(FluidSimulation3D);

#[godot_api]
impl FluidSimulation3D {
    /// `render_mode`: each particle drawn on its own.
    #[constant]
    const PARTICLES: i32 = RenderMode::Particles as i32;
    /// `render_mode`: one body of water.
    #[constant]
    const SURFACE: i32 = RenderMode::Surface as i32;

    /// Positions (m, local) by particle id. Reads the GPU back: call it when needed, not every
    /// frame.
    #[func]
    fn get_positions(&self) -> PackedVector3Array {
        self.read(|b| b.positions())
    }

    /// Velocities (m/s) by particle id. Reads the GPU back.
    #[func]
    fn get_velocities(&self) -> PackedVector3Array {
        self.read(|b| b.velocities())
    }

    /// SURFACE's texture for the viewport's camera, or null in PARTICLES mode: per pixel (rows
    /// from the top) the smoothed view depth (m; 0 where there is no fluid), the thickness (m),
    /// the speed colour as RGBA8 bits in a float, and 1. For your own compositing; its image
    /// reads the GPU back.
    #[func]
    fn get_surface_texture(&self) -> Option<Gd<Texture2Drd>> {
        self.surface.as_ref().map(ScreenSurface::texture)
    }
}

impl FluidNode for FluidSimulation3D {
    type Space = Space3;
    const CLASS: &'static str = "FluidSimulation3D";

    fn driver(&self) -> &Driver<Space3> {
        &self.driver
    }

    fn with_driver(&mut self, f: impl FnOnce(&mut Driver<Space3>, &Settings<Space3>, &mut dyn Canvas)) {
        let settings = self.settings();
        let mesh = self.particle_mesh();
        let bounds = self.bounds.abs();
        let mut instance = self.ensure_children();
        f(
            &mut self.driver,
            &settings,
            &mut Canvas3D {
                instance: &mut instance,
                mesh,
                bounds,
            },
        );
    }

    fn multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.driver.backend()?;
        self.instance.as_ref().and_then(|i| i.get_multimesh())
    }

    fn force_cpu(&self) -> bool {
        self.force_cpu
    }

    fn push_bodies(&mut self) {
        let pushes = self.driver.take_body_pushes();
        if !pushes.is_empty() {
            let fluid = self.to_gd().upcast::<Node3D>();
            self.scene_colliders.apply_pushes(&fluid, pushes);
        }
    }
}

impl FluidSimulation3D {
    /// The internal children that draw the particles and the outline (made once; a node out of
    /// the tree may hold children too), and the particles' one.
    fn ensure_children(&mut self) -> Gd<MultiMeshInstance3D> {
        if self.instance.is_none() {
            let instance = MultiMeshInstance3D::new_alloc();
            self.base_mut()
                .add_child_ex(&instance)
                .internal(InternalMode::FRONT)
                .done();
            self.instance = Some(instance);
        }
        if self.outline.is_none() {
            let outline = MeshInstance3D::new_alloc();
            self.base_mut()
                .add_child_ex(&outline)
                .internal(InternalMode::FRONT)
                .done();
            self.outline = Some(outline);
        }
        self.instance.clone().expect("made above")
    }

    fn read(&self, f: impl Fn(&dyn Backend<Space3>) -> Vec<glam::DVec3>) -> PackedVector3Array {
        let Some(backend) = self.driver.backend() else {
            return PackedVector3Array::new();
        };
        f(backend)
            .iter()
            .map(|v| Vector3::new(v.x as f32, v.y as f32, v.z as f32))
            .collect()
    }

    /// Validated physics, spawn and drawing settings; each new complaint is reported once.
    fn settings(&mut self) -> Settings<Space3> {
        let name = self.base().get_name().to_string();
        self.driver.set_name(name);
        let mut params = FluidParams::<Space3>::realtime();
        let mut v = Validator::new("FluidParameters3D");
        match &self.parameters {
            Some(p) => FluidParameters3D::to_core(p, &mut params, &mut v),
            None => v
                .messages
                .push("FluidSimulation3D.parameters is empty: using the realtime preset".into()),
        }
        let mut messages = std::mem::take(&mut v.messages);
        let mut v = Validator::new("ParticleSpawner3D");
        let spawn = match &self.spawner {
            Some(s) => s.bind().spec(&mut v, params.particle_spacing),
            None => ParticleSpawner3D::new_gd().bind().spec(&mut v, params.particle_spacing),
        };
        messages.append(&mut v.messages);
        let mut v = Validator::new("FluidSimulation3D");
        let corner = v.check_vector("bounds.position", self.bounds.position, Vector3::ZERO);
        let size = v.check_vector("bounds.size", self.bounds.size, Vector3::new(1.6, 1.0, 0.6));
        let bounds = Aabb::new(corner, size).abs();
        let f64s = |p: Vector3| glam::DVec3::new(p.x as f64, p.y as f64, p.z as f64);
        params.bounds_min = f64s(bounds.position);
        params.bounds_max = f64s(bounds.end());
        let point = v.check_vector("interaction_point", self.interaction_point, Vector3::ZERO);
        params.interaction_point = f64s(point);
        params.interaction_strength = v.check("interaction_strength", self.interaction_strength, 0.0);
        params.interaction_radius = v.check("interaction_radius", self.interaction_radius, 0.0);
        let render = RenderSettings {
            particle_size: v.check("particle_size", self.particle_size, 0.012) as f32,
            speed_range: v.check("speed_range", self.speed_range, 3.0) as f32,
        };
        let push_scale = mass_scale(v.check("water_density", self.water_density, 1000.0), &params);
        messages.append(&mut v.messages);
        let fluid = self.to_gd().upcast::<Node3D>();
        let found = self
            .scene_colliders
            .gather(&fluid, self.collision_mask, self.two_way_coupling, push_scale);
        messages.extend(found.messages.into_iter().map(|m| format!("FluidSimulation3D: {m}")));
        for m in messages {
            self.driver.warn_once(m);
        }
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

    /// Draws this frame's SURFACE (just before Godot draws the frame), or frees it and shows the
    /// particles in PARTICLES mode, while stopped, without a camera, or where it cannot run
    /// (said once). Hidden, it keeps its buffers and records nothing.
    fn update_surface(&mut self) {
        let mut v = Validator::new("FluidSimulation3D");
        let scale = v.check("surface_resolution_scale", self.surface_resolution_scale, 1.0) as f32;
        let size = v.check("particle_size", self.particle_size, 0.012);
        // The spheres of the surface overlap however small the particles are drawn: at least
        // 0.75 spacing, so that a settled fluid leaves no holes between them (holes are depth
        // steps, whose normals sparkle).
        let mut params = FluidParams::<Space3>::realtime();
        if let Some(p) = &self.parameters {
            FluidParameters3D::to_core(p, &mut params, &mut Validator::new("FluidParameters3D"));
        }
        let radius = size.max(SURFACE_SPHERE_SPACINGS * params.particle_spacing) as f32;
        let frame = match self.render_mode {
            RenderMode::Surface => self.surface_frame(scale, radius),
            RenderMode::Particles => None,
        };
        let drawn = match frame {
            None => Ok(false),
            Some(_) if !self.base().is_visible_in_tree() => Ok(self.surface.is_some()),
            Some(frame) => self.draw_surface(&frame).map(|()| true),
        };
        match drawn {
            Ok(true) => {}
            Ok(false) => self.surface = None,
            Err(e) => {
                v.messages.push(format!(
                    "FluidSimulation3D.render_mode = SURFACE cannot run ({e}): drawing particles"
                ));
                self.surface = None;
            }
        }
        for m in v.messages {
            self.driver.warn_once(m);
        }
        let particles = self.surface.is_none();
        if let Some(instance) = &mut self.instance {
            if instance.is_visible() != particles {
                instance.set_visible(particles);
            }
        }
    }

    fn draw_surface(&mut self, frame: &SurfaceFrame) -> Result<(), String> {
        if self.surface.is_none() {
            let made = ScreenSurface::new(&mut self.base_mut())?;
            self.surface = Some(made);
        }
        self.surface.as_mut().expect("made above").draw(frame)
    }

    /// The SURFACE frame for the viewport's camera, while the simulation runs.
    fn surface_frame(&self, scale: f32, radius: f32) -> Option<SurfaceFrame> {
        self.driver.backend()?;
        let instance = self.instance.as_ref()?;
        let multimesh = instance.get_multimesh()?;
        let viewport = self.base().get_viewport()?;
        let camera = viewport.get_camera_3d()?;
        let size = viewport.get_visible_rect().size * scale;
        Some(SurfaceFrame {
            camera: camera.get_camera_transform(),
            projection: camera.get_camera_projection(),
            size: Vector2i::new(size.x.ceil() as i32, size.y.ceil() as i32),
            local_to_world: instance.get_global_transform(),
            instances: RenderingServer::singleton().multimesh_get_buffer_rd_rid(multimesh.get_rid()),
            count: multimesh.get_instance_count().max(0) as u32,
            radius,
            centre: self.bounds.abs().center(),
        })
    }

    fn particle_mesh(&mut self) -> Gd<Mesh> {
        if let Some(mesh) = &self.mesh {
            return mesh.clone();
        }
        self.sphere.get_or_insert_with(unit_sphere).clone()
    }

    /// Rebuilds the outline when what it shows changed: the tank's edges, and in the editor the
    /// spawn regions' edges and the particles to come (as points, while they stay few).
    fn update_outline(&mut self) {
        let editor = Engine::singleton().is_editor_hint();
        let mut params = FluidParams::<Space3>::realtime();
        if let Some(p) = &self.parameters {
            FluidParameters3D::to_core(p, &mut params, &mut Validator::new("FluidParameters3D"));
        }
        let spec = self.spawner.as_ref().map(|s| {
            s.bind()
                .spec(&mut Validator::new("ParticleSpawner3D"), params.particle_spacing)
        });
        let Some(spec) = spec else {
            return;
        };
        let key = (self.bounds.abs(), spec.clone(), self.show_bounds);
        if self.outline_of.as_ref() == Some(&key) {
            return;
        }
        let Some(outline) = &mut self.outline else {
            return;
        };
        let mut mesh = ImmediateMesh::new_gd();
        if self.show_bounds {
            let material = line_material();
            mesh.surface_begin_ex(PrimitiveType::LINES).material(&material).done();
            mesh.surface_set_color(Color::from_rgba(0.8, 0.85, 0.9, 0.9));
            add_box_edges(&mut mesh, key.0);
            if editor {
                mesh.surface_set_color(Color::from_rgba(0.2, 0.5, 1.0, 0.8));
                for region in &spec.regions {
                    let min = Vector3::new(region.min.x as f32, region.min.y as f32, region.min.z as f32);
                    let max = Vector3::new(region.max.x as f32, region.max.y as f32, region.max.z as f32);
                    add_box_edges(&mut mesh, Aabb::new(min, max - min));
                }
            }
            mesh.surface_end();
            // A preview of where the particles start, while it stays cheap: the count is known
            // before anything is spawned (a tiny spacing over a big box asks for billions).
            if editor && spec.count() > 0 && spec.count() <= PREVIEW_MAX_PARTICLES {
                mesh.surface_begin_ex(PrimitiveType::POINTS).material(&material).done();
                mesh.surface_set_color(Color::from_rgba(0.3, 0.6, 1.0, 0.8));
                for p in spec.spawn().positions {
                    mesh.surface_add_vertex(Vector3::new(p.x as f32, p.y as f32, p.z as f32));
                }
                mesh.surface_end();
            }
        }
        outline.set_mesh(&mesh);
        self.outline_of = Some(key);
    }
}

/// The twelve edges of `b` as line segments.
fn add_box_edges(mesh: &mut Gd<ImmediateMesh>, b: Aabb) {
    let corner = |i: usize| {
        let pick = |bit: usize, lo: f32, hi: f32| if i & bit != 0 { hi } else { lo };
        let (lo, hi) = (b.position, b.end());
        Vector3::new(pick(1, lo.x, hi.x), pick(2, lo.y, hi.y), pick(4, lo.z, hi.z))
    };
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                mesh.surface_add_vertex(corner(i));
                mesh.surface_add_vertex(corner(i | bit));
            }
        }
    }
}

/// Unshaded lines and points in their vertex colour.
fn line_material() -> Gd<StandardMaterial3D> {
    let mut material = StandardMaterial3D::new_gd();
    material.set_shading_mode(ShadingMode::UNSHADED);
    material.set_flag(Flags::ALBEDO_FROM_VERTEX_COLOR, true);
    material.set_transparency(Transparency::ALPHA);
    material
}

/// Turns the quad to the camera (in the shadow pass to the light, so shadows are discs too) at
/// the instance's scale, and shades the unit disc on it as a lit sphere in the instance's speed
/// colour: two triangles a particle where a sphere mesh takes dozens.
const IMPOSTOR_SHADER: &str = "shader_type spatial;

void vertex() {
    float scale = length(MODEL_MATRIX[0].xyz);
    MODELVIEW_MATRIX = VIEW_MATRIX * mat4(INV_VIEW_MATRIX[0] * scale, INV_VIEW_MATRIX[1] * scale,
        INV_VIEW_MATRIX[2] * scale, MODEL_MATRIX[3]);
    MODELVIEW_NORMAL_MATRIX = mat3(MODELVIEW_MATRIX);
}

void fragment() {
    vec2 d = UV * 2.0 - 1.0;
    float r2 = dot(d, d);
    if (r2 > 1.0) {
        discard;
    }
    NORMAL = normalize(vec3(d.x, -d.y, sqrt(1.0 - r2)));
    ALBEDO = COLOR.rgb;
    ROUGHNESS = 0.25;
}
";

/// A 2 x 2 quad (unit radius, scaled by `particle_size` per instance) drawn as a sphere impostor.
fn unit_sphere() -> Gd<Mesh> {
    let mut shader = Shader::new_gd();
    shader.set_code(IMPOSTOR_SHADER);
    let mut material = ShaderMaterial::new_gd();
    material.set_shader(&shader);
    let mut quad = QuadMesh::new_gd();
    quad.set_size(Vector2::new(2.0, 2.0));
    quad.set_material(&material);
    quad.upcast()
}
