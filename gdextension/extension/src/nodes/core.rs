//! What the 2D and the 3D node share, written once over the dimension: the settings, validated
//! and cached until a property is set or a resource emits `changed`; the physics tick with its
//! frame budget; the colliders and the bodies' pushes; and the script API ([`fluid_node_api`]).
//! A node class only says how it reads its typed properties and how it draws.

use std::cell::Cell;
use std::rc::Rc;

use godot::classes::{Gradient, Resource};
use godot::prelude::*;
use sph_core::params::table::Declaration;
use sph_core::params::validate::check_vector;
use sph_core::params::SolverPreset;
use sph_core::{placement, BodySum, Collider, FluidParams, Issue, Space};

use super::class_table::NODE_PROPERTIES;
use super::drain::{self, Drain};
use super::emitter::{self, Emitter};
use super::generated::NodeScalars;
use super::queries::FieldDemand;
use super::scene_colliders::{Gathered, LevelStats};
use super::spawner::SpawnerValues;
use crate::render::gradient_table;
use crate::sim::driver::{Canvas, Driver, Settings, Warning};
use crate::sim::{Backend, Dimension, RenderSettings};

/// The names of a node's classes, for messages.
#[derive(Clone, Copy, Debug)]
pub struct ClassNames {
    /// The node's class.
    pub node: &'static str,
    /// Its parameter resource's class.
    pub parameters: &'static str,
    /// Its spawner resource's class.
    pub spawner: &'static str,
}

/// A node's properties in the core's types, before validation.
pub struct Inputs<S: Space> {
    /// The parameter resource's values, if there is one, with what their conversion found and
    /// the preset it was made from.
    pub params: Option<(FluidParams<S>, Vec<Issue>, String)>,
    /// The spawner's values (a default spawner's when there is none).
    pub spawner: SpawnerValues<S>,
    /// The tank's corner and size.
    pub bounds: (S::Vector, S::Vector),
    /// Where the pointer pushes or pulls.
    pub interaction_point: S::Vector,
    /// The plain properties.
    pub scalars: NodeScalars,
    /// The speed colours.
    pub gradient: Option<Gd<Gradient>>,
}

/// A node's settings, validated.
pub struct NodeSettings<S: Dimension> {
    /// What the simulation runs with.
    pub sim: Settings<S>,
    /// The plain properties, in their ranges.
    pub scalars: NodeScalars,
    /// Godot mass units per fluid mass unit, for the bodies' pushes.
    pub push_scale: f64,
}

/// The state both nodes keep besides their properties: the simulation and the cache of its
/// settings.
pub struct NodeCore<S: Dimension> {
    /// The simulation.
    pub driver: Driver<S>,
    names: ClassNames,
    /// The node's name as the driver's messages last took it (compared each frame without a
    /// copy: names are interned).
    name: StringName,
    /// Set by a property's setter and by a watched resource's `changed`.
    stale: Rc<Cell<bool>>,
    /// The resources whose `changed` is connected, with the connection.
    watched: Vec<(Gd<Resource>, Callable)>,
    cached: Option<Rc<NodeSettings<S>>>,
    /// When gameplay last asked the water (the field is built while it does).
    pub field_demand: FieldDemand,
    /// The level geometry's grids, with the last bake's time.
    pub level: LevelStats,
}

impl<S: Dimension> NodeCore<S> {
    /// A stopped simulation for the node class `class` (`FluidSimulation2D` or `3D`).
    pub fn new(class: &'static str) -> Self {
        let names = ClassNames {
            node: class,
            parameters: if S::DIM == 2 {
                "FluidParameters2D"
            } else {
                "FluidParameters3D"
            },
            spawner: if S::DIM == 2 {
                "ParticleSpawner2D"
            } else {
                "ParticleSpawner3D"
            },
        };
        NodeCore {
            driver: Driver::new(class),
            names,
            name: StringName::default(),
            stale: Rc::new(Cell::new(true)),
            watched: Vec::new(),
            cached: None,
            field_demand: FieldDemand::default(),
            level: LevelStats::default(),
        }
    }

    /// The class names of the node and its resources.
    pub fn names(&self) -> ClassNames {
        self.names
    }

    /// Marks the settings stale: a property changed.
    pub fn touch(&self) {
        self.stale.set(true);
    }

    /// Backend-side reads, empty while stopped.
    pub fn read<T>(&self, f: impl Fn(&dyn Backend<S>) -> Vec<T>) -> Vec<T> {
        self.driver.backend().map(f).unwrap_or_default()
    }

    /// Connects `changed` of the node's current resources (disconnecting those it no longer
    /// holds); a new set makes the settings stale.
    fn watch(&mut self, resources: Vec<Gd<Resource>>) {
        let same =
            resources.len() == self.watched.len() && resources.iter().zip(&self.watched).all(|(r, (w, _))| r == w);
        if same {
            return;
        }
        self.unwatch();
        for mut resource in resources {
            let stale = self.stale.clone();
            let callable = Callable::from_fn("sph_fluid_settings_changed", move |_: &[&Variant]| stale.set(true));
            resource.connect("changed", &callable);
            self.watched.push((resource, callable));
        }
        self.stale.set(true);
    }

    /// Disconnects every watched resource.
    pub fn unwatch(&mut self) {
        for (mut resource, callable) in self.watched.drain(..) {
            if resource.is_connected("changed", &callable) {
                resource.disconnect("changed", &callable);
            }
        }
    }

    /// Validates `inputs` into new settings, reporting each problem once.
    fn rebuild(&mut self, inputs: Inputs<S>) -> Rc<NodeSettings<S>>
    where
        FluidParams<S>: Default + SolverPreset,
    {
        let names = self.names;
        let report = |class: &'static str, issues: Vec<Issue>, driver: &mut Driver<S>| {
            for issue in issues {
                driver.warn_once(Warning::Parameter(class, issue.parameter), format!("{class}.{issue}"));
            }
        };
        let defaults = FluidParams::<S>::default();
        let mut params = match inputs.params {
            Some((p, mut issues, preset)) => {
                let (p, more) = p.validated_from(&preset);
                issues.extend(more);
                report(names.parameters, issues, &mut self.driver);
                p
            }
            None => {
                let message = format!("{}.parameters is empty: using the realtime preset", names.node);
                self.driver
                    .warn_once(Warning::Parameter(names.node, "parameters"), message);
                defaults
            }
        };
        let (spawn, issues) = inputs.spawner.spec(params.particle_spacing);
        report(names.spawner, issues, &mut self.driver);
        let (scalars, mut issues) = inputs.scalars.validated(S::DIM);
        let (mut corner, mut size) = inputs.bounds;
        let mut point = inputs.interaction_point;
        check_vector::<S>(&mut corner, defaults.bounds_min, declaration("bounds"), &mut issues);
        check_vector::<S>(
            &mut size,
            defaults.bounds_max - defaults.bounds_min,
            declaration("bounds"),
            &mut issues,
        );
        check_vector::<S>(
            &mut point,
            S::Vector::default(),
            declaration("interaction_point"),
            &mut issues,
        );
        report(names.node, issues, &mut self.driver);
        for axis in 0..S::DIM {
            let (a, b) = (corner[axis], corner[axis] + size[axis]);
            params.bounds_min[axis] = a.min(b);
            params.bounds_max[axis] = a.max(b);
        }
        params.interaction_point = point;
        params.open_bounds = scalars.remove_outside_bounds;
        params.interaction_strength = scalars.interaction_strength;
        params.interaction_radius = scalars.interaction_radius;
        let settings = Rc::new(NodeSettings {
            sim: Settings {
                spawn,
                params,
                render: RenderSettings {
                    particle_size: scalars.particle_size as f32,
                    speed_range: scalars.speed_range as f32,
                },
                gradient: gradient_table(inputs.gradient.as_ref()),
                search: scalars.neighbour_search.into(),
                force_cpu: scalars.force_cpu,
                max_particles: scalars.max_particles.max(0) as usize,
                profile_passes: scalars.profile_passes,
            },
            push_scale: mass_scale(scalars.water_density, &params),
            scalars,
        });
        self.cached = Some(settings.clone());
        self.stale.set(false);
        settings
    }
}

impl<S: Dimension> Drop for NodeCore<S> {
    /// A node freed without leaving the tree (never added, say) leaves no connection behind.
    fn drop(&mut self) {
        self.unwatch();
    }
}

/// A node property's declaration.
fn declaration(name: &str) -> &'static Declaration {
    &NODE_PROPERTIES
        .iter()
        .find(|p| p.decl.name == name)
        .unwrap_or_else(|| panic!("the class table declares {name}"))
        .decl
}

/// Godot mass units per fluid mass unit, for a fluid that weighs `water_density` (Godot mass
/// per unit length^DIM) at rest: the fluid's own mass per volume at rest is a particle's mass
/// per spawn-lattice cell (the rest density is a kernel sum, a few per cent above it).
pub fn mass_scale<S: Space>(water_density: f64, params: &FluidParams<S>) -> f64 {
    water_density * params.particle_spacing.powi(S::DIM as i32) / params.particle_mass
}

/// What a fluid node class gives the shared code, generated with the class from its table.
pub trait NodeClass {
    /// The node's dimension.
    type Space: Dimension;

    /// The shared state.
    fn core(&self) -> &NodeCore<Self::Space>;

    /// The shared state, to change.
    fn core_mut(&mut self) -> &mut NodeCore<Self::Space>;

    /// The node's name, for messages.
    fn name(&self) -> StringName;

    /// The resources whose `changed` makes the settings stale.
    fn resources(&self) -> Vec<Gd<Resource>>;

    /// The properties in the core's types.
    fn inputs(&self) -> Inputs<Self::Space>;

    /// The scene's bodies whose layer meets the collision mask, as colliders in the node's frame.
    fn gather_colliders(&mut self, settings: &NodeSettings<Self::Space>) -> Gathered<Self::Space>;

    /// Gives the bodies what the fluid pushed them with.
    fn apply_pushes(&mut self, pushes: Vec<BodySum<Self::Space>>);
}

/// What a fluid node class says itself: how it draws, and what is below it.
pub trait FluidNode: NodeClass {
    /// The emitters below the node, in its frame.
    fn emitters(&self) -> Vec<Box<dyn Emitter<Self::Space>>>;

    /// The drains below the node, in its frame.
    fn drains(&self) -> Vec<Box<dyn Drain<Self::Space>>>;

    /// Runs `f` on the shared state with the canvas that draws in `settings`' style.
    fn with_canvas(
        &mut self,
        settings: &NodeSettings<Self::Space>,
        f: impl FnOnce(&mut NodeCore<Self::Space>, &mut dyn Canvas),
    );
}

/// The node's validated settings: the cached ones, or new ones when a property or a watched
/// resource changed.
pub fn settings<N: NodeClass>(node: &mut N) -> Rc<NodeSettings<N::Space>>
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let resources = node.resources();
    let name = node.name();
    let core = node.core_mut();
    if core.name != name {
        core.driver.set_name(name.to_string());
        core.name = name;
    }
    core.watch(resources);
    if let (false, Some(cached)) = (core.stale.get(), &core.cached) {
        return cached.clone();
    }
    let inputs = node.inputs();
    node.core_mut().rebuild(inputs)
}

/// This frame's colliders, their complaints reported once.
pub(super) fn colliders<N: NodeClass>(node: &mut N, settings: &NodeSettings<N::Space>) -> Vec<Collider<N::Space>> {
    let found = node.gather_colliders(settings);
    let core = node.core_mut();
    let class = core.names.node;
    // The latest bake's figures stay until another bake runs.
    let baked = found.level.bake_seconds > 0.0 || found.level.bake_points > 0;
    let latest = if baked { found.level } else { core.level };
    core.level = LevelStats {
        bake_seconds: latest.bake_seconds,
        bake_points: latest.bake_points,
        ..found.level
    };
    for (kind, message) in found.messages {
        core.driver.warn_once(kind, format!("{class}: {message}"));
    }
    found.colliders
}

/// Applies the settings and runs `frames` frames of `frame_time` seconds, then gives the
/// bodies their pushes.
pub fn advance<N: FluidNode>(node: &mut N, frame_time: f64, frames: u32)
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let s = settings(node);
    advance_with(node, &s, frame_time, frames);
}

/// Tells the driver whether `node` has emitters: a simulation it starts then makes room for them.
pub fn note_emitters<N: FluidNode>(node: &mut N) {
    let present = !node.emitters().is_empty();
    node.core_mut().driver.set_emitters(present);
}

/// [`advance`] with the settings already at hand.
fn advance_with<N: FluidNode>(node: &mut N, s: &NodeSettings<N::Space>, frame_time: f64, frames: u32) {
    let colliders = colliders(node, s);
    note_emitters(node);
    let run = |node: &mut N, frames| {
        node.with_canvas(s, |core, canvas| {
            core.driver.set_field(core.field_demand.wanted());
            core.driver.advance(&s.sim, &colliders, canvas, frame_time, frames);
        });
    };
    if frames == 0 {
        run(node, 0);
    }
    // Frame by frame: the emitters place each frame's layers where its start has the jet.
    for _ in 0..frames {
        drain::drain(node);
        emitter::emit(node, s, frame_time);
        run(node, 1);
        drain::count(node);
    }
    let pushes = node.core_mut().driver.take_body_pushes();
    if !pushes.is_empty() {
        node.apply_pushes(pushes);
    }
}

/// One physics tick: a frame if the node is not paused and the frame budget allows, else
/// (unpaused) only the settings.
pub fn physics_tick<N: FluidNode>(node: &mut N, delta: f64)
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let s = settings(node);
    if s.scalars.paused {
        return;
    }
    let ticks = s.scalars.max_ticks_per_frame as u32;
    let within = node
        .core_mut()
        .driver
        .within_frame_budget(ticks, s.scalars.frame_budget_ms);
    // A skipped tick still applies what changed (a new spawner restarts), without a step.
    advance_with(node, &s, delta, u32::from(within));
}

/// Respawns the particles and starts again.
pub fn reset<N: FluidNode>(node: &mut N)
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    node.core().touch();
    let s = settings(node);
    let colliders = colliders(node, &s);
    node.with_canvas(&s, |core, canvas| core.driver.reset(&s.sim, &colliders, canvas));
}

/// Stops the simulation and takes its drawing out of the scene.
pub fn stop<N: FluidNode>(node: &mut N)
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let s = settings(node);
    node.with_canvas(&s, |core, canvas| core.driver.stop(canvas));
    node.core_mut().unwatch();
}

/// Adds particles before the next frame's steps (see the generated `add_particles`): refused
/// whole, with an error naming the problem, when the arrays differ in length, a value is not
/// finite or a position is outside the tank. Unless `allow_overlap`, a particle closer than
/// `placement::MIN_SEPARATION` spacings to another is dropped.
pub fn add_particles<N: FluidNode>(
    node: &mut N,
    positions: Vec<<N::Space as Space>::Vector>,
    velocities: Vec<<N::Space as Space>::Vector>,
    allow_overlap: bool,
) where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let s = settings(node);
    let class = node.core().names.node;
    let (lo, hi) = (s.sim.params.bounds_min, s.sim.params.bounds_max);
    let finite = |v: &<N::Space as Space>::Vector| (0..N::Space::DIM).all(|a| v[a].is_finite());
    let inside = |v: &<N::Space as Space>::Vector| (0..N::Space::DIM).all(|a| v[a] >= lo[a] && v[a] <= hi[a]);
    let check = || {
        if positions.len() != velocities.len() {
            return Err(format!(
                "{} positions and {} velocities: one velocity per position",
                positions.len(),
                velocities.len()
            ));
        }
        if let Some(i) = positions.iter().position(|p| !finite(p)) {
            return Err(format!("positions[{i}] is not finite"));
        }
        if let Some(i) = velocities.iter().position(|v| !finite(v)) {
            return Err(format!("velocities[{i}] is not finite"));
        }
        match positions.iter().position(|p| !inside(p)) {
            Some(i) => Err(format!("positions[{i}] = {:?} is outside the bounds", positions[i])),
            None => Ok(()),
        }
    };
    if let Err(problem) = check() {
        return godot_error!("{class}.add_particles: {problem}; nothing is added");
    }
    // At most a cell of the neighbour search, which the GPU's check walks.
    let p = &s.sim.params;
    let apart = if allow_overlap {
        0.0
    } else {
        (placement::MIN_SEPARATION * p.particle_spacing).min(p.smoothing_radius)
    };
    if !node
        .core_mut()
        .driver
        .add_particles(&positions, &velocities, 0.0, apart)
    {
        godot_error!("{class}.add_particles: the simulation is not running; nothing is added");
    }
}

/// Removes the particles inside a shape before the next frame's steps (see the generated
/// `remove_particles_in`), or reports why it cannot.
pub fn remove_particles_in<N: FluidNode>(node: &mut N, shape: Result<Collider<N::Space>, String>) {
    let class = node.core().names.node;
    let result = shape.and_then(|c| match node.core_mut().driver.backend_mut() {
        Some(backend) => backend.remove_inside(&[c], None),
        None => Err("the simulation is not running".to_owned()),
    });
    if let Err(why) = result {
        godot_error!("{class}.remove_particles_in: {why}; nothing is removed");
    }
}

/// The `#[func]`s both fluid nodes have, over [`FluidNode`] (their positions and velocities,
/// typed by dimension, are generated with the classes).
macro_rules! fluid_node_api {
    ($class:ident) => {
        #[godot_api(secondary)]
        impl $class {
            /// `render_mode`: each particle drawn on its own.
            #[constant]
            const PARTICLES: i32 = RenderMode::Particles as i32;
            /// `render_mode`: one body of water.
            #[constant]
            const SURFACE: i32 = RenderMode::Surface as i32;

            /// Respawns the particles and starts again.
            #[func]
            fn reset(&mut self) {
                core::reset(self);
            }

            /// Advances `frames` physics frames now (each `substeps` substeps), even while paused.
            #[func]
            fn step(&mut self, frames: i32) {
                let tick = 1.0 / Engine::singleton().get_physics_ticks_per_second().max(1) as f64;
                core::advance(self, tick, frames.max(0) as u32);
            }

            /// Advances one frame of `delta` seconds now, even while paused. Adaptive mode
            /// covers `delta`; fixed mode runs `substeps` of `time_step` whatever `delta` is. A
            /// negative or non-finite `delta` is rejected with a warning.
            #[func]
            fn simulate(&mut self, delta: f64) {
                if !(delta.is_finite() && delta >= 0.0) {
                    let class = self.core.names().node;
                    let message = format!("{class}.simulate: delta = {delta} is not a finite time >= 0: no step");
                    self.core.driver.warn_once(Warning::BadDelta, message);
                    return;
                }
                core::advance(self, delta, 1);
            }

            /// Substeps the last frame ran.
            #[func]
            fn get_last_substeps(&self) -> i32 {
                self.core.driver.last_substeps() as i32
            }

            /// Fluid seconds simulated since the start or the last `reset()`. Against the wall
            /// clock it tells whether the fluid keeps real time.
            #[func]
            fn get_simulated_time(&self) -> f64 {
                self.core.driver.simulated_time()
            }

            /// Physics ticks skipped by the frame budget (`max_ticks_per_frame`) since the start.
            #[func]
            fn get_skipped_ticks(&self) -> i64 {
                self.core.driver.skipped_ticks() as i64
            }

            /// Compute dispatches the GPU recorded in the last frame that simulated (the
            /// instance pass included; 0 on the CPU backend).
            #[func]
            fn get_last_dispatches(&self) -> i64 {
                self.core
                    .driver
                    .backend()
                    .map_or(0, |b| b.last_dispatches() as i64)
            }

            /// The most constraint iterations a substep of the last frame ran: the parameters'
            /// `iterations`, or fewer where `max_density_error` stopped them early (0 for the
            /// Forces solver). On the GPU as of its latest statistics, two or three frames late.
            #[func]
            fn get_last_iterations(&self) -> i32 {
                self.core
                    .driver
                    .backend()
                    .map_or(0, |b| b.frame_stats().max_iterations as i32)
            }

            /// Particle-substeps whose new state was NaN or infinite and was rejected (the
            /// particle kept its position and stopped), since the start. On the GPU as of its
            /// latest statistics, which arrive without a stall, two or three frames late.
            #[func]
            fn get_rejected_count(&self) -> i64 {
                self.core
                    .driver
                    .backend()
                    .map_or(0, |b| b.rejected_count() as i64)
            }

            /// The most particles this node can simulate here: on the GPU, what the device's
            /// dispatch limit and the storage-buffer range of the largest buffer (the neighbour
            /// lists) allow; on the CPU, what a spawner allows (4194304).
            #[func]
            fn get_device_max_particles(&self) -> i64 {
                crate::sim::max_particles::<<Self as crate::nodes::core::NodeClass>::Space>(self.force_cpu) as i64
            }

            /// Live particles (0 before the first frame or after a failure). On the GPU as of
            /// its latest readback, which arrives without a stall, two or three frames late.
            #[func]
            fn get_particle_count(&self) -> i32 {
                self.core
                    .driver
                    .backend()
                    .map_or(0, |b| b.particle_count() as i32)
            }

            /// What came and went since the start, as a Dictionary of ints: `spawned`, `added`
            /// (asked for by add_particles() or emitted), `dropped` (of those, the ones the
            /// budget had no room for or add_particles() found on other particles), `removed` (drained, expired, out of open bounds or removed
            /// by remove_particles_in()), `expired` (of those, the ones whose emitter's lifetime
            /// ended) and `live` (spawned + added - dropped - removed), and `budget` (the slots
            /// allocated). On the GPU as of its latest readback, like
            /// get_particle_count(). Empty while stopped.
            #[func]
            fn get_particle_counts(&self) -> VarDictionary {
                let mut counts = VarDictionary::new();
                if let Some(b) = self.core.driver.backend() {
                    let c = b.population();
                    counts.set("spawned", c.spawned as i64);
                    counts.set("added", c.added as i64);
                    counts.set("dropped", c.dropped as i64);
                    counts.set("removed", c.removed as i64);
                    counts.set("expired", self.core.driver.expired() as i64);
                    counts.set("live", b.particle_count() as i64);
                    counts.set("budget", b.capacity() as i64);
                }
                counts
            }

            /// The distance grids that level geometry (tile layers, trimeshes, height maps,
            /// grid maps, CSG) is baked into, as a Dictionary: `grids`, `bytes` (their memory,
            /// on the device and in the CPU copy each), `last_bake_ms` (the latest bake's
            /// time; a bake runs when a source or its place changes) and `last_bake_points` (the
            /// grid points it computed: an edit of a source that stays in place is baked again
            /// only in the columns of points near what changed) and `bakes` (how many ran since
            /// the node entered the tree).
            #[func]
            fn get_level_stats(&self) -> VarDictionary {
                let level = self.core.level;
                let mut stats = VarDictionary::new();
                stats.set("grids", level.grids as i64);
                stats.set("bytes", level.bytes as i64);
                stats.set("last_bake_ms", level.bake_seconds * 1000.0);
                stats.set("last_bake_points", level.bake_points as i64);
                stats.set("bakes", level.bakes as i64);
                stats
            }

            /// `"gpu"` or `"cpu"` while running, `""` otherwise.
            #[func]
            fn get_backend(&self) -> GString {
                self.core.driver.backend().map_or("", |b| b.kind()).into()
            }

            /// Why the simulation stopped, or `""`.
            #[func]
            fn get_failure(&self) -> GString {
                GString::from(self.core.driver.failure().unwrap_or(""))
            }

            /// `Vector2(density, near density)` in id order (get_particle_ids()), as of the last step (the
            /// position-based solver: the density at its last iteration, and near density 0).
            /// Reads the GPU back.
            #[func]
            fn get_densities(&self) -> PackedVector2Array {
                self.core
                    .read(|b| b.densities())
                    .iter()
                    .map(|d| Vector2::new(d[0], d[1]))
                    .collect()
            }

            /// Milliseconds one substep took, averaged over the last measured frame (GPU
            /// timestamps on the GPU backend, which arrive a few frames late); -1 while unknown.
            #[func]
            fn get_step_ms(&self) -> f64 {
                self.core
                    .driver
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
                for (name, ms) in self.core.read(|b| b.pass_times()) {
                    times.set(name, ms);
                }
                times
            }

            /// The MultiMesh that draws the particles (one instance per particle), or null.
            #[func]
            fn get_multimesh(&self) -> Option<Gd<MultiMesh>> {
                self.core.driver.backend()?;
                self.view.multimesh()
            }
        }
    };
}
pub(crate) use fluid_node_api;
