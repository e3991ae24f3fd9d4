//! What the 2D and the 3D node share besides the driver: the neighbour-search choice, the speed
//! colours, the frame budget's validation, and the API over [`FluidNode`].

use godot::classes::multi_mesh::TransformFormat;
use godot::classes::{Gradient, Mesh, MultiMesh};
use godot::prelude::*;
use sph_core::NeighbourSearch;

use super::validate::Validator;
use crate::sim::driver::{Canvas, Driver, Settings};
use crate::sim::gpu::layout::GRADIENT_SAMPLES;
use crate::sim::Dimension;

/// How the simulation finds each particle's neighbours.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum NeighbourSearchMode {
    /// Spatial hash on the GPU: O(N) per step. The normal choice.
    Hash = 0,
    /// Every pair, O(N^2): the report's method, kept as the benchmark baseline and test oracle.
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

/// How a fluid node draws its particles.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum RenderMode {
    /// Each particle on its own (a disc, or the node's mesh), coloured by speed.
    Particles = 0,
    /// A continuous body of water built from the particles on the GPU.
    Surface = 1,
}

/// The default speed colours: blue when still, through cyan and yellow, to red.
pub fn default_gradient() -> Gd<Gradient> {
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

/// `gradient` (or the default) sampled into the instance pass's colour table.
pub fn gradient_table(gradient: Option<&Gd<Gradient>>) -> Vec<[f32; 4]> {
    let mut gradient = gradient.cloned().unwrap_or_else(default_gradient);
    (0..GRADIENT_SAMPLES)
        .map(|i| {
            let c = gradient.sample(i as f32 / (GRADIENT_SAMPLES - 1) as f32);
            [c.r, c.g, c.b, c.a]
        })
        .collect()
}

/// A MultiMesh of `count` instances of `mesh` with colours in `format`, its bounds given (the GPU
/// writes the instances, so Godot cannot compute them).
pub fn particle_multimesh(format: TransformFormat, mesh: &Gd<Mesh>, count: usize, bounds: Aabb) -> Gd<MultiMesh> {
    let mut multimesh = MultiMesh::new_gd();
    multimesh.set_transform_format(format);
    multimesh.set_use_colors(true);
    multimesh.set_mesh(mesh);
    multimesh.set_instance_count(count as i32);
    multimesh.set_custom_aabb(bounds);
    multimesh
}

/// Godot mass units per fluid mass unit, for a fluid that weighs `water_density` (Godot mass
/// per unit length^DIM) at rest: the fluid's own mass per volume at rest is a particle's mass
/// per spawn-lattice cell (the rest density is a kernel sum, a few per cent above it).
pub fn mass_scale<S: sph_core::Space>(water_density: f64, params: &sph_core::FluidParams<S>) -> f64 {
    water_density * params.particle_spacing.powi(S::DIM as i32) / params.particle_mass
}

/// The frame budget's two properties, validated: (ticks, milliseconds).
pub fn frame_budget(v: &mut Validator, max_ticks_per_frame: i32, frame_budget_ms: f64) -> (u32, f64) {
    let ticks = v.check("max_ticks_per_frame", max_ticks_per_frame as f64, 4.0) as u32;
    (ticks, v.check("frame_budget_ms", frame_budget_ms, 25.0))
}

/// What a fluid node gives the API it shares with the other dimension's node
/// ([`fluid_node_api`]).
pub trait FluidNode {
    /// The node's dimension.
    type Space: Dimension;
    /// The node's class, for messages.
    const CLASS: &'static str;

    /// The simulation.
    fn driver(&self) -> &Driver<Self::Space>;

    /// Runs `f` on the simulation with the node's validated settings and its canvas.
    fn with_driver(&mut self, f: impl FnOnce(&mut Driver<Self::Space>, &Settings<Self::Space>, &mut dyn Canvas));

    /// The MultiMesh that draws the particles, while running.
    fn multimesh(&self) -> Option<Gd<MultiMesh>>;

    /// Whether the node asks for the CPU solver.
    fn force_cpu(&self) -> bool;

    /// Gives the scene's bodies what the fluid pushed them with (as far as the backend has
    /// reported it), after each advance.
    fn push_bodies(&mut self);

    /// Applies the settings and runs `frames` frames of `frame_time` seconds.
    fn advance(&mut self, frame_time: f64, frames: u32) {
        self.with_driver(|driver, settings, canvas| driver.advance(settings, canvas, frame_time, frames));
        self.push_bodies();
    }

    /// One physics tick: a frame if the frame budget allows, else only the settings.
    fn physics_tick(&mut self, delta: f64, max_ticks_per_frame: i32, frame_budget_ms: f64) {
        let mut v = Validator::new(Self::CLASS);
        let (ticks, ms) = frame_budget(&mut v, max_ticks_per_frame, frame_budget_ms);
        let mut within = false;
        self.with_driver(|driver, settings, canvas| {
            for m in v.messages {
                driver.warn_once(m);
            }
            within = driver.within_frame_budget(ticks, ms);
            // A skipped tick still applies what changed (a new spawner restarts), without a step.
            driver.advance(settings, canvas, delta, u32::from(within));
        });
        self.push_bodies();
    }
}

/// The `#[func]`s both fluid nodes have, over [`FluidNode`] (their positions and velocities,
/// typed by dimension, are the nodes' own).
macro_rules! fluid_node_api {
    ($class:ident) => {
        #[godot_api(secondary)]
        impl $class {
            /// Respawns the particles and starts again.
            #[func]
            fn reset(&mut self) {
                self.with_driver(|driver, settings, canvas| driver.reset(settings, canvas));
            }

            /// Advances `frames` physics frames now (each `substeps` substeps), even while paused.
            #[func]
            fn step(&mut self, frames: i32) {
                let tick = 1.0 / Engine::singleton().get_physics_ticks_per_second().max(1) as f64;
                self.advance(tick, frames.max(0) as u32);
            }

            /// Advances one frame of `delta` seconds now, even while paused. Adaptive mode
            /// covers `delta`; fixed mode runs `substeps` of `time_step` whatever `delta` is. A
            /// negative or non-finite `delta` is rejected with a warning.
            #[func]
            fn simulate(&mut self, delta: f64) {
                if !(delta.is_finite() && delta >= 0.0) {
                    let message = format!(
                        "{}.simulate: delta = {delta} is not a finite time >= 0: no step",
                        Self::CLASS
                    );
                    self.with_driver(|driver, _, _| driver.warn_once(message));
                    return;
                }
                self.advance(delta, 1);
            }

            /// Substeps the last frame ran.
            #[func]
            fn get_last_substeps(&self) -> i32 {
                self.driver().last_substeps() as i32
            }

            /// Fluid seconds simulated since the start or the last `reset()`. Against the wall
            /// clock it tells whether the fluid keeps real time.
            #[func]
            fn get_simulated_time(&self) -> f64 {
                self.driver().simulated_time()
            }

            /// Physics ticks skipped by the frame budget (`max_ticks_per_frame`) since the start.
            #[func]
            fn get_skipped_ticks(&self) -> i64 {
                self.driver().skipped_ticks() as i64
            }

            /// Compute dispatches the GPU recorded in the last frame that simulated (the
            /// instance pass included; 0 on the CPU backend).
            #[func]
            fn get_last_dispatches(&self) -> i64 {
                self.driver().backend().map_or(0, |b| b.last_dispatches() as i64)
            }

            /// Particle-substeps whose new state was NaN or infinite and was rejected (the
            /// particle kept its position and stopped), since the start. On the GPU as of its
            /// latest statistics, which arrive without a stall, two or three frames late.
            #[func]
            fn get_rejected_count(&self) -> i64 {
                self.driver().backend().map_or(0, |b| b.rejected_count() as i64)
            }

            /// The most particles this node can simulate here: on the GPU, what the device's
            /// dispatch limit allows; on the CPU, what a spawner allows (4194304).
            #[func]
            fn get_max_particles(&self) -> i64 {
                crate::sim::max_particles(self.force_cpu()) as i64
            }

            /// Number of simulated particles (0 before the first frame or after a failure).
            #[func]
            fn get_particle_count(&self) -> i32 {
                self.driver().backend().map_or(0, |b| b.particle_count() as i32)
            }

            /// `"gpu"` or `"cpu"` while running, `""` otherwise.
            #[func]
            fn get_backend(&self) -> GString {
                self.driver().backend().map_or("", |b| b.kind()).into()
            }

            /// Why the simulation stopped, or `""`.
            #[func]
            fn get_failure(&self) -> GString {
                GString::from(self.driver().failure().unwrap_or(""))
            }

            /// `Vector2(density, near density)` by particle id, as of the last step (the
            /// position-based solver: the density at its last iteration, and near density 0).
            /// Reads the GPU back.
            #[func]
            fn get_densities(&self) -> PackedVector2Array {
                let Some(backend) = self.driver().backend() else {
                    return PackedVector2Array::new();
                };
                backend
                    .densities()
                    .iter()
                    .map(|d| Vector2::new(d[0], d[1]))
                    .collect()
            }

            /// Milliseconds one substep took, averaged over the last measured frame (GPU
            /// timestamps on the GPU backend, which arrive a few frames late); -1 while unknown.
            #[func]
            fn get_step_ms(&self) -> f64 {
                self.driver()
                    .backend()
                    .and_then(|b| b.last_step_ms())
                    .unwrap_or(-1.0)
            }

            /// With `profile_passes` on: the GPU milliseconds of each pass of the first step of
            /// a recent frame (timestamps, a few frames late), keyed by their order and shader,
            /// as `"03 fluid/32_scan_totals.glsl"`, in the order they ran. Empty otherwise, and
            /// on the CPU backend.
            #[func]
            fn get_pass_times(&self) -> VarDictionary {
                let mut times = VarDictionary::new();
                for (name, ms) in self
                    .driver()
                    .backend()
                    .map(|b| b.pass_times())
                    .unwrap_or_default()
                {
                    times.set(name, ms);
                }
                times
            }

            /// The MultiMesh that draws the particles (one instance per particle), or null.
            #[func]
            fn get_multimesh(&self) -> Option<Gd<MultiMesh>> {
                self.multimesh()
            }
        }
    };
}
pub(crate) use fluid_node_api;
