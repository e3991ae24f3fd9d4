use std::collections::HashMap;

use godot::classes::mesh::PrimitiveType;
use godot::classes::multi_mesh::TransformFormat;
use godot::classes::rendering_server::ArrayType;
use godot::classes::{
    ArrayMesh, Engine, Gradient, INode2D, Mesh, MultiMesh, Node2D, RenderingServer, Shader, ShaderMaterial,
};
use godot::prelude::*;
use sph_core::{plan_substeps, FluidParams, NeighbourSearch, Space2, SpawnData, SpawnSpec};

use super::parameters::FluidParameters2D;
use super::spawner::{ParticleSpawner2D, MAX_SPAWN_COUNT};
use super::validate::Validator;
use crate::gpu::layout::{GRADIENT_SAMPLES, MAX_NEIGHBOURS_2D};
use crate::sim::cpu_fluid_2d::CpuFluid2D;
use crate::sim::gpu_fluid_2d::GpuFluid2D;
use crate::sim::{sim_params_2d, Backend2D, RenderSettings};

/// The editor previews the spawned particles only up to this many (past it, only the regions).
const PREVIEW_MAX_PARTICLES: u64 = 20_000;

/// How the simulation finds each particle's neighbours.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum NeighbourSearchMode {
    /// Spatial hash on the GPU: O(N) per step. The normal choice.
    Hash = 0,
    /// Every pair, O(N^2): the seed's method, kept as the benchmark baseline and test oracle.
    BruteForce = 1,
}

impl From<NeighbourSearchMode> for NeighbourSearch {
    fn from(m: NeighbourSearchMode) -> Self {
        match m {
            NeighbourSearchMode::Hash => NeighbourSearch::Hash,
            NeighbourSearchMode::BruteForce => NeighbourSearch::BruteForce,
        }
    }
}

/// The canvas item that draws the particles: a child of the node's own, so it follows the
/// node's transform, visibility, modulate and z-index, with a material of its own (the disc cut)
/// that leaves the node's `material` property to the user.
struct ParticleLayer {
    item: Rid,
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
        ParticleLayer { item }
    }
}

impl Drop for ParticleLayer {
    fn drop(&mut self) {
        RenderingServer::singleton().free_rid(self.item);
    }
}

/// A running simulation and what draws it (the layer first: the canvas must forget the
/// MultiMesh before it is freed).
struct Running {
    /// Held for its `Drop`, which takes the particles off the canvas.
    _layer: ParticleLayer,
    backend: Box<dyn Backend2D>,
    multimesh: Gd<MultiMesh>,
    spawn: SpawnSpec<Space2>,
    gradient: Vec<[f32; 4]>,
}

/// A 2D SPH particle fluid (the seed paper's equations) simulated in compute shaders and drawn
/// as one MultiMesh, with no GPU-to-CPU copy per frame. Drop it in a scene, press play.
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

    /// Drawn radius of a particle (px, 0 to 100).
    #[export_group(name = "Rendering")]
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

    running: Option<Running>,
    last_substeps: u32,
    /// Fluid seconds simulated since the start.
    simulated_time: f64,
    /// The rendered frame whose physics ticks are being counted, and how many ran in it.
    budget_frame: u64,
    ticks_in_frame: u32,
    skipped_ticks: u64,
    failed: Option<String>,
    /// The last message printed of each kind of warning (see `warn_once`).
    warned: HashMap<String, String>,
    quad: Option<Gd<ArrayMesh>>,
    disc_material: Option<Gd<ShaderMaterial>>,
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
            max_ticks_per_frame: 4,
            frame_budget_ms: 25.0,
            interaction_point: Vector2::ZERO,
            interaction_strength: 0.0,
            interaction_radius: 100.0,
            particle_size: 3.0,
            speed_range: 600.0,
            gradient: None,
            mesh: None,
            running: None,
            last_substeps: 0,
            simulated_time: 0.0,
            budget_frame: u64::MAX,
            ticks_in_frame: 0,
            skipped_ticks: 0,
            failed: None,
            warned: HashMap::new(),
            quad: None,
            disc_material: None,
            base,
        }
    }

    fn process(&mut self, _delta: f64) {
        if Engine::singleton().is_editor_hint() {
            // The editor preview follows every inspector edit.
            self.base_mut().queue_redraw();
        }
    }

    fn physics_process(&mut self, delta: f64) {
        if Engine::singleton().is_editor_hint() || self.paused {
            return;
        }
        // A skipped tick still applies what changed (a new spawner restarts), without a step.
        let frames = u32::from(self.within_frame_budget());
        self.advance(delta, frames);
    }

    fn enter_tree(&mut self) {
        // A node added without resources gets the realtime preset and a default spawner, in the
        // editor too, so its inspector shows what it will simulate.
        self.parameters
            .get_or_insert_with(|| FluidParameters2D::from_params(&FluidParams::realtime()));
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

#[godot_api]
impl FluidSimulation2D {
    /// Respawns the particles and starts again.
    #[func]
    fn reset(&mut self) {
        self.stop();
        self.failed = None;
        self.start();
    }

    /// Advances `frames` physics frames now (each `substeps` substeps), even while paused.
    #[func]
    fn step(&mut self, frames: i32) {
        let tick = 1.0 / Engine::singleton().get_physics_ticks_per_second().max(1) as f64;
        self.advance(tick, frames.max(0) as u32);
    }

    /// Advances one frame of `delta` seconds now, even while paused. Adaptive mode covers
    /// `delta`; fixed mode runs `substeps` of `time_step` whatever `delta` is. A negative or
    /// non-finite `delta` is rejected with a warning.
    #[func]
    fn simulate(&mut self, delta: f64) {
        if !(delta.is_finite() && delta >= 0.0) {
            self.warn_once(format!(
                "FluidSimulation2D.simulate: delta = {delta} is not a finite time >= 0: no step"
            ));
            return;
        }
        self.advance(delta, 1);
    }

    /// Substeps the last frame ran.
    #[func]
    fn get_last_substeps(&self) -> i32 {
        self.last_substeps as i32
    }

    /// Fluid seconds simulated since the start or the last `reset()`. Against the wall clock it
    /// tells whether the fluid keeps real time.
    #[func]
    fn get_simulated_time(&self) -> f64 {
        self.simulated_time
    }

    /// Physics ticks skipped by the frame budget (`max_ticks_per_frame`) since the start.
    #[func]
    fn get_skipped_ticks(&self) -> i64 {
        self.skipped_ticks as i64
    }

    /// Compute dispatches the GPU recorded in the last frame that simulated (the instance pass
    /// included; 0 on the CPU backend).
    #[func]
    fn get_last_dispatches(&self) -> i64 {
        self.running.as_ref().map_or(0, |r| r.backend.last_dispatches() as i64)
    }

    /// Particle-substeps whose new state was NaN or infinite and was rejected (the particle kept
    /// its position and stopped), since the start. Reads the GPU back.
    #[func]
    fn get_rejected_count(&self) -> i64 {
        self.running.as_ref().map_or(0, |r| r.backend.rejected_count() as i64)
    }

    /// The most particles this node can simulate here: on the GPU, what the device's dispatch
    /// limit allows; on the CPU, what a spawner allows (4194304).
    #[func]
    fn get_max_particles(&self) -> i64 {
        let cpu = MAX_SPAWN_COUNT;
        if self.force_cpu {
            return cpu as i64;
        }
        RenderingServer::singleton()
            .get_rendering_device()
            .map_or(cpu, |rd| GpuFluid2D::max_particles(&rd).min(cpu)) as i64
    }

    /// Number of simulated particles (0 before the first frame or after a failure).
    #[func]
    fn get_particle_count(&self) -> i32 {
        self.running.as_ref().map_or(0, |r| r.backend.particle_count() as i32)
    }

    /// `"gpu"` or `"cpu"` while running, `""` otherwise.
    #[func]
    fn get_backend(&self) -> GString {
        self.running.as_ref().map_or("", |r| r.backend.kind()).into()
    }

    /// Why the simulation stopped, or `""`.
    #[func]
    fn get_failure(&self) -> GString {
        GString::from(self.failed.as_deref().unwrap_or(""))
    }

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

    /// `Vector2(density, near density)` by particle id, as of the last step (the position-based
    /// solver: the density at its last iteration, and near density 0). Reads the GPU back.
    #[func]
    fn get_densities(&self) -> PackedVector2Array {
        self.read(|b| b.densities())
    }

    /// Milliseconds one substep took, averaged over the last measured frame (GPU timestamps on
    /// the GPU backend, which arrive a few frames late); -1 while unknown.
    #[func]
    fn get_step_ms(&self) -> f64 {
        self.running
            .as_ref()
            .and_then(|r| r.backend.last_step_ms())
            .unwrap_or(-1.0)
    }

    /// The MultiMesh that draws the particles (one instance per particle), or null.
    #[func]
    fn get_multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.running.as_ref().map(|r| r.multimesh.clone())
    }
}

impl FluidSimulation2D {
    /// Counts this physics tick against the rendered frame's budget; false (with one warning)
    /// when the budget is spent and the tick is to be skipped.
    fn within_frame_budget(&mut self) -> bool {
        let frame = Engine::singleton().get_process_frames();
        if frame != self.budget_frame {
            self.budget_frame = frame;
            self.ticks_in_frame = 0;
        }
        self.ticks_in_frame += 1;
        let ticks = self.ticks_in_frame;
        let tick_ms = self
            .running
            .as_ref()
            .and_then(|r| r.backend.last_step_ms())
            .map(|ms| ms * self.last_substeps.max(1) as f64);
        let mut v = Validator::new("FluidSimulation2D");
        let max_ticks = v.check("max_ticks_per_frame", self.max_ticks_per_frame as f64, 4.0) as u32;
        let budget_ms = v.check("frame_budget_ms", self.frame_budget_ms, 25.0);
        for m in std::mem::take(&mut v.messages) {
            self.warn_once(m);
        }
        let fits = tick_ms.is_none_or(|ms| ticks as f64 * ms <= budget_ms);
        if ticks == 1 || (ticks <= max_ticks && fits) {
            return true;
        }
        self.skipped_ticks += 1;
        let name = self.base().get_name();
        self.warn_once(format!(
            "FluidSimulation2D '{name}': the simulation does not fit the frame budget \
             (max_ticks_per_frame = {max_ticks}, frame_budget_ms = {budget_ms}); physics ticks \
             past it are skipped, so the fluid now runs slower than real time"
        ));
        false
    }

    fn read(&self, f: impl Fn(&dyn Backend2D) -> Vec<[f32; 2]>) -> PackedVector2Array {
        let Some(running) = &self.running else {
            return PackedVector2Array::new();
        };
        f(running.backend.as_ref())
            .iter()
            .map(|v| Vector2::new(v[0], v[1]))
            .collect()
    }

    /// Validated physics and spawn settings; each new complaint is reported once.
    fn settings(&mut self) -> (FluidParams<Space2>, SpawnSpec<Space2>, RenderSettings) {
        let mut params = FluidParams::<Space2>::water();
        let mut v = Validator::new("FluidParameters2D");
        match &self.parameters {
            Some(p) => p.bind().to_core(&mut params, &mut v),
            None => self.warn_once("FluidSimulation2D.parameters is empty: using the water preset".into()),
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
        messages.append(&mut v.messages);
        for m in messages {
            self.warn_once(m);
        }
        (params, spawn, render)
    }

    /// Prints `message` unless it is the last one printed of its kind (its wording, numbers
    /// aside): a bad value warns once however many frames it stays, a new value warns again, and
    /// what is remembered stays as small as the number of kinds.
    fn warn_once(&mut self, message: String) {
        let kind = warning_kind(&message);
        if self.warned.get(&kind) != Some(&message) {
            godot_warn!("{message}");
            self.warned.insert(kind, message);
        }
    }

    fn gradient_table(&self) -> Vec<[f32; 4]> {
        let mut gradient = self.gradient.clone().unwrap_or_else(default_gradient);
        (0..GRADIENT_SAMPLES)
            .map(|i| {
                let c = gradient.sample(i as f32 / (GRADIENT_SAMPLES - 1) as f32);
                [c.r, c.g, c.b, c.a]
            })
            .collect()
    }

    fn particle_mesh(&mut self) -> Gd<Mesh> {
        if let Some(mesh) = &self.mesh {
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

    fn start(&mut self) {
        let (params, spawn, render) = self.settings();
        // Refuse before allocating: a tiny spacing in a big region asks for billions.
        let requested = spawn.count();
        let max = self.get_max_particles() as u64;
        if requested > max {
            return self.fail(format!(
                "the spawner asks for {requested} particles, more than the {max} this device allows"
            ));
        }
        self.simulated_time = 0.0;
        let data = spawn.spawn();
        let positions: Vec<[f32; 2]> = data.positions.iter().map(|p| [p.x as f32, p.y as f32]).collect();
        let velocities: Vec<[f32; 2]> = data.velocities.iter().map(|v| [v.x as f32, v.y as f32]).collect();
        let n = positions.len();
        let max = self.get_max_particles() as usize;
        if n > max {
            return self.fail(format!(
                "the spawner asks for {n} particles, more than the {max} this device allows"
            ));
        }

        let mut multimesh = MultiMesh::new_gd();
        multimesh.set_transform_format(TransformFormat::TRANSFORM_2D);
        multimesh.set_use_colors(true);
        multimesh.set_mesh(&self.particle_mesh());
        multimesh.set_instance_count(n as i32);
        // The GPU writes the instances, so Godot cannot compute their bounds: give the tank's.
        let margin = render.particle_size.max(1.0);
        let b = self.bounds.abs().grow(margin);
        multimesh.set_custom_aabb(Aabb::new(
            Vector3::new(b.position.x, b.position.y, -1.0),
            Vector3::new(b.size.x, b.size.y, 2.0),
        ));

        let mut backend = self.make_backend(&params, render, data, &positions, &velocities);
        if n > 0 {
            if let Err(e) = backend.attach_multimesh(multimesh.get_rid()) {
                return self.fail(e);
            }
        }
        let gradient = self.gradient_table();
        backend.set_gradient(&gradient);
        backend.set_params(&params, render);
        // Draw the spawn state before the first step.
        if let Err(e) = backend.run_frame(0, self.neighbour_search.into()) {
            return self.fail(e);
        }
        let material = self.particle_material();
        let layer = ParticleLayer::new(self.base().get_canvas_item(), &multimesh, material);
        self.running = Some(Running {
            _layer: layer,
            backend,
            multimesh,
            spawn,
            gradient,
        });
        self.base_mut().queue_redraw();
    }

    /// The GPU backend where it can run, else the CPU solver with one warning saying why.
    fn make_backend(
        &mut self,
        params: &FluidParams<Space2>,
        render: RenderSettings,
        data: SpawnData<Space2>,
        positions: &[[f32; 2]],
        velocities: &[[f32; 2]],
    ) -> Box<dyn Backend2D> {
        if !self.force_cpu {
            let reason = match RenderingServer::singleton().get_rendering_device() {
                Some(rd) => {
                    match GpuFluid2D::new(
                        rd,
                        sim_params_2d(params, render, positions.len() as u32),
                        positions,
                        velocities,
                    ) {
                        Ok(gpu) => return Box::new(gpu),
                        Err(e) => e.to_string(),
                    }
                }
                None => "there is no RenderingDevice (headless, or the Compatibility renderer)".to_owned(),
            };
            let name = self.base().get_name();
            self.warn_once(format!(
                "FluidSimulation2D '{name}': {reason}; running the CPU reference solver instead"
            ));
        }
        Box::new(CpuFluid2D::new(data, *params, render))
    }

    fn fail(&mut self, reason: String) {
        godot_error!("FluidSimulation2D '{}' stopped: {reason}", self.base().get_name());
        self.failed = Some(reason);
    }

    fn stop(&mut self) {
        if let Some(running) = self.running.take() {
            drop(running);
            self.base_mut().queue_redraw();
        }
    }

    fn advance(&mut self, frame_time: f64, frames: u32) {
        if self.failed.is_some() {
            return;
        }
        let (params, spawn, render) = self.settings();
        if self.running.as_ref().is_some_and(|r| r.spawn != spawn) {
            self.stop();
        }
        if self.running.is_none() {
            self.start();
        }
        let gradient = self.gradient_table();
        let search = self.neighbour_search.into();
        let Some(running) = &mut self.running else {
            return;
        };
        if running.gradient != gradient {
            running.backend.set_gradient(&gradient);
            running.gradient = gradient;
        }
        let mut capped = false;
        let mut error = None;
        for _ in 0..frames {
            let seen = running.backend.frame_stats();
            let plan = plan_substeps(&params, frame_time, seen.max_speed, seen.max_acceleration);
            capped |= plan.capped;
            running.backend.set_params(
                &FluidParams {
                    time_step: plan.dt,
                    ..params
                },
                render,
            );
            if let Err(e) = running.backend.run_frame(plan.count, search) {
                error = Some(e);
                break;
            }
            self.last_substeps = plan.count;
            self.simulated_time += plan.count as f64 * plan.dt;
        }
        if let Some(e) = error {
            self.stop();
            return self.fail(e);
        }
        let overflows = self
            .running
            .as_ref()
            .map_or(0, |r| r.backend.frame_stats().list_overflows);
        if overflows > 0 {
            let name = self.base().get_name();
            self.warn_once(format!(
                "FluidSimulation2D '{name}': particles with more than {MAX_NEIGHBOURS_2D} neighbours within \
                 smoothing_radius (the fluid is compressed far beyond its rest density, or spawned too \
                 densely for target_density): the extra neighbours are left out of those steps"
            ));
        }
        if capped {
            let name = self.base().get_name();
            self.warn_once(format!(
                "FluidSimulation2D '{name}': a frame needed more than max_substeps = {} adaptive substeps; \
                 the fluid now runs slower than real time",
                params.max_substeps
            ));
        }
    }

    fn draw_spawn_preview(&mut self) {
        let Some(spawner) = self.spawner.clone() else {
            return;
        };
        let mut params = FluidParams::<Space2>::water();
        if let Some(p) = &self.parameters {
            p.bind().to_core(&mut params, &mut Validator::new("FluidParameters2D"));
        }
        let spec = spawner
            .bind()
            .spec(&mut Validator::new("ParticleSpawner2D"), params.particle_spacing);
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

/// A warning's wording with its numbers (signs, decimals and exponents included) left out: what
/// `warn_once` remembers.
fn warning_kind(message: &str) -> String {
    let chars: Vec<char> = message.chars().collect();
    let mut kind = String::with_capacity(message.len());
    let mut in_number = false;
    for (i, &c) in chars.iter().enumerate() {
        let next_is_digit = chars.get(i + 1).is_some_and(char::is_ascii_digit);
        let numeric = c.is_ascii_digit()
            || (matches!(c, '-' | '+') && next_is_digit)
            || (in_number && matches!(c, '.' | 'e' | '-' | '+'));
        if !numeric {
            kind.push(c);
        } else if !in_number {
            kind.push('#');
        }
        in_number = numeric;
    }
    kind
}

fn default_gradient() -> Gd<Gradient> {
    let mut g = Gradient::new_gd();
    g.set_offsets(&PackedFloat32Array::from(&[0.0, 0.35, 0.7, 1.0][..]));
    g.set_colors(&PackedColorArray::from(
        &[
            Color::from_rgb(0.08, 0.25, 0.85),
            Color::from_rgb(0.2, 0.75, 1.0),
            Color::from_rgb(1.0, 0.9, 0.3),
            Color::from_rgb(1.0, 0.25, 0.1),
        ][..],
    ));
    g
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

#[cfg(test)]
mod tests {
    use super::warning_kind;

    #[test]
    fn warnings_differing_only_in_numbers_are_one_kind() {
        let a = warning_kind("FluidParameters2D.smoothing_radius = 0.5 is outside its range [1, 200]: clamped to 1");
        let b = warning_kind("FluidParameters2D.smoothing_radius = -3e-7 is outside its range [1, 200]: clamped to 1");
        assert_eq!(a, b);
        assert_eq!(
            a,
            "FluidParameters#D.smoothing_radius = # is outside its range [#, #]: clamped to #"
        );
        assert_ne!(
            a,
            warning_kind("FluidParameters2D.target_density = 20 is outside its range [0, 10]: clamped to 10")
        );
    }
}
