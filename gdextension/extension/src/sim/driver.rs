//! The life of a simulation frame by frame, the same for the 2D and the 3D node: start (the
//! spawn-count check, the backend from the factory, the CPU fallback's warning), advance (the
//! substep plan, live parameters, the frame budget), stop, save and restore, and warnings that
//! are given once.
//! A node only validates its inspector values into [`Settings`] and says how to draw.

use std::collections::HashMap;

use godot::classes::Engine;
use godot::prelude::*;
use sph_core::{
    placement, plan_substeps, BodySum, Collider, FieldGrid, FluidParams, Lifetimes, NeighbourSearch, SpawnSpec,
    MAX_BRUTE_FORCE_PARTICLES,
};

use super::state::SimState;
use super::{create_backend, default_max_particles, max_particles, Backend, Dimension, RenderSettings};

/// Everything a frame needs from the node, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings<S: Dimension> {
    /// The physics.
    pub params: FluidParams<S>,
    /// Where the particles start; a change restarts the simulation.
    pub spawn: SpawnSpec<S>,
    /// The particle budget (0: the spawner's count); a change restarts the simulation.
    pub max_particles: usize,
    /// Drawing settings of the instance pass.
    pub render: RenderSettings,
    /// The speed-colour table (`GRADIENT_SAMPLES` RGBA entries).
    pub gradient: Vec<[f32; 4]>,
    /// Hash or brute force.
    pub search: NeighbourSearch,
    /// The CPU solver even where the GPU could run (applies on a start).
    pub force_cpu: bool,
    /// GPU timestamps around the passes of one step per frame ([`Backend::pass_times`]).
    pub profile_passes: bool,
}

/// The kinds of warning a simulation gives, each printed once while its message stays the
/// same ([`Driver::warn_once`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Warning {
    /// A parameter's value was replaced: its class and its name.
    Parameter(&'static str, &'static str),
    /// Ticks were skipped by the frame budget.
    FrameBudget,
    /// Particles had more neighbours than their lists hold.
    NeighbourOverflow,
    /// An adaptive frame needed more than `max_substeps`.
    SubstepCap,
    /// The GPU could not run the simulation; the CPU does.
    CpuFallback,
    /// A call was given a time that cannot be simulated.
    BadDelta,
    /// More collider shapes are in range than the fluid takes.
    ColliderLimit,
    /// A collider shape (by its node) cannot be used.
    UnsupportedShape(InstanceId),
    /// The still level geometry's one field cannot be baked.
    StillLevel,
    /// A drawing setting was capped or a render mode cannot run.
    Drawing,
    /// The particle budget is below the spawner's count.
    Budget,
    /// The particle budget is full: the emitters wait.
    BudgetFull,
    /// An emitter's property (by the node and the property's name) cannot be used as it is.
    Emitter(InstanceId, &'static str),
    /// A drain (by its node) cannot be used.
    Drain(InstanceId),
    /// Brute force was asked for more particles than it searches.
    BruteForceLimit,
}

/// What draws the particles: the node's MultiMesh and its place in the scene.
pub trait Canvas {
    /// Makes a MultiMesh for `count` particles, puts it in the scene and returns it, for the
    /// backend to write its instances into.
    fn show(&mut self, count: usize, render: &RenderSettings) -> Rid;
    /// Takes the particles out of the scene and frees the MultiMesh.
    fn hide(&mut self);
}

/// A running simulation.
struct Running<S: Dimension> {
    backend: Box<dyn Backend<S>>,
    spawn: SpawnSpec<S>,
    max_particles: usize,
    gradient: Vec<[f32; 4]>,
    /// The particles that leave at a set time.
    lifetimes: Lifetimes,
}

/// The tally that counts the particles whose lifetime ended (no node's instance id: those of
/// nodes never have the top bit set).
const EXPIRED_TALLY: u64 = u64::MAX;

/// Runs one node's simulation.
pub struct Driver<S: Dimension> {
    /// The node's class, for messages.
    class: &'static str,
    /// The node's name, for messages.
    name: String,
    running: Option<Running<S>>,
    last_substeps: u32,
    /// Fluid seconds simulated since the start.
    simulated_time: f64,
    /// Substeps run since the start.
    steps: u64,
    /// The rendered frame whose physics ticks are being counted, and how many ran in it.
    budget_frame: u64,
    ticks_in_frame: u32,
    skipped_ticks: u64,
    failed: Option<String>,
    /// The last message printed of each kind of warning (see [`Driver::warn_once`]).
    warned: HashMap<Warning, String>,
    /// Whether the gameplay field is built after each frame.
    field: bool,
    /// Whether the node has emitters (a budget of 0 then means [`EMITTER_BUDGET`]).
    emitters: bool,
}

/// The budget a `max_particles` of 0 gives a node with emitters (at most what the device
/// allows, at least the spawner's count).
pub const EMITTER_BUDGET: usize = 16384;

impl<S: Dimension> Driver<S> {
    /// A stopped simulation for a node of class `class`.
    pub fn new(class: &'static str) -> Self {
        Driver {
            class,
            name: String::new(),
            running: None,
            last_substeps: 0,
            simulated_time: 0.0,
            steps: 0,
            budget_frame: u64::MAX,
            ticks_in_frame: 0,
            skipped_ticks: 0,
            failed: None,
            warned: HashMap::new(),
            field: false,
            emitters: false,
        }
    }

    /// Names the node in the messages from now on.
    pub fn set_name(&mut self, name: String) {
        self.name = name;
    }

    /// Whether the node has emitters, which a simulation started from now on makes room for.
    pub fn set_emitters(&mut self, present: bool) {
        self.emitters = present;
    }

    /// The budget a start with `settings` allocates for `spawned` particles: `max_particles`,
    /// or where it is 0, the spawner's count ([`EMITTER_BUDGET`] with emitters, within what
    /// the backend it will run on allows); never below the spawner's count.
    fn budget(&self, settings: &Settings<S>, spawned: usize) -> usize {
        let asked = match settings.max_particles {
            0 if self.emitters => EMITTER_BUDGET.min(default_max_particles::<S>(settings.force_cpu)),
            n => n,
        };
        asked.max(spawned)
    }

    /// The running backend, if any.
    pub fn backend(&self) -> Option<&dyn Backend<S>> {
        self.running.as_ref().map(|r| r.backend.as_ref())
    }

    /// The running backend, to change, if any.
    pub fn backend_mut(&mut self) -> Option<&mut dyn Backend<S>> {
        match &mut self.running {
            Some(r) => Some(r.backend.as_mut()),
            None => None,
        }
    }

    /// Appends particles before the next frame's steps (those beyond the budget, and with
    /// `apart` above 0 those closer than it to another or to the water, are dropped and
    /// counted); with a `lifetime` above 0 (s), they leave that much simulated time later.
    /// Returns false, adding nothing, while the simulation is not running.
    pub fn add_particles(
        &mut self,
        positions: &[S::Vector],
        velocities: &[S::Vector],
        lifetime: f64,
        apart: f64,
    ) -> bool {
        let Some(running) = &mut self.running else {
            return false;
        };
        // The call's own particles kept apart here; the backend keeps them off the water.
        let kept = placement::spread_out::<S>(positions, apart);
        let refused = kept.iter().filter(|&&k| !k).count();
        let ids = if refused == 0 {
            running.backend.add_particles(positions, velocities, apart, 0)
        } else {
            let keep = |values: &[S::Vector]| -> Vec<S::Vector> {
                values.iter().zip(&kept).filter(|(_, &k)| k).map(|(&v, _)| v).collect()
            };
            running
                .backend
                .add_particles(&keep(positions), &keep(velocities), apart, refused)
        };
        if lifetime > 0.0 {
            running.lifetimes.add(ids, self.simulated_time + lifetime);
        }
        true
    }

    /// Particles whose lifetime ended since the start (on the GPU as of its latest readback).
    pub fn expired(&self) -> u64 {
        self.backend().map_or(0, |b| b.drained(EXPIRED_TALLY))
    }

    /// Why the simulation stopped, if it did.
    pub fn failure(&self) -> Option<&str> {
        self.failed.as_deref()
    }

    /// Fluid seconds simulated since the start.
    pub fn simulated_time(&self) -> f64 {
        self.simulated_time
    }

    /// Substeps run since the start.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// What the fluid gave each body slot since the last call (see
    /// [`Backend::take_body_pushes`]); nothing while stopped.
    pub fn take_body_pushes(&mut self) -> Vec<BodySum<S>> {
        self.running
            .as_mut()
            .map_or_else(Vec::new, |r| r.backend.take_body_pushes())
    }

    /// Builds the gameplay field after each frame from the next one on, or no longer.
    pub fn set_field(&mut self, on: bool) {
        self.field = on;
    }

    /// Physics ticks the frame budget skipped since the start.
    pub fn skipped_ticks(&self) -> u64 {
        self.skipped_ticks
    }

    /// Substeps of the last frame that ran.
    pub fn last_substeps(&self) -> u32 {
        self.last_substeps
    }

    /// Prints `message` unless it is the last one printed of its `kind`: a bad value warns once
    /// however many frames it stays, a new value warns again, and what is remembered stays as
    /// small as the number of kinds.
    pub fn warn_once(&mut self, kind: Warning, message: String) {
        if self.warned.get(&kind) != Some(&message) {
            godot_warn!("{message}");
            self.warned.insert(kind, message);
        }
    }

    /// Stops, forgets a failure and starts again from the spawner.
    pub fn reset(&mut self, settings: &Settings<S>, colliders: &[Collider<S>], canvas: &mut dyn Canvas) {
        self.stop(canvas);
        self.failed = None;
        self.start(settings, colliders, canvas);
    }

    /// Frees the simulation and takes its particles out of the scene.
    pub fn stop(&mut self, canvas: &mut dyn Canvas) {
        if self.running.take().is_some() {
            canvas.hide();
        }
    }

    /// Counts this physics tick against the rendered frame's budget (at most `max_ticks`
    /// ticks, and past the first only while the ticks so far, at the measured cost of one, fit
    /// in `budget_ms`); false, with one warning, when the tick is to be skipped.
    pub fn within_frame_budget(&mut self, max_ticks: u32, budget_ms: f64) -> bool {
        let frame = Engine::singleton().get_process_frames();
        if frame != self.budget_frame {
            self.budget_frame = frame;
            self.ticks_in_frame = 0;
        }
        self.ticks_in_frame += 1;
        let ticks = self.ticks_in_frame;
        let tick_ms = self
            .backend()
            .and_then(|b| b.last_step_ms())
            .map(|ms| ms * self.last_substeps.max(1) as f64);
        let fits = tick_ms.is_none_or(|ms| ticks as f64 * ms <= budget_ms);
        if ticks == 1 || (ticks <= max_ticks && fits) {
            return true;
        }
        self.skipped_ticks += 1;
        self.warn_once(
            Warning::FrameBudget,
            format!(
                "{} '{}': the simulation does not fit the frame budget (max_ticks_per_frame = {max_ticks}, \
             frame_budget_ms = {budget_ms}); physics ticks past it are skipped, so the fluid now runs \
             slower than real time",
                self.class, self.name
            ),
        );
        false
    }

    /// Applies `settings` and this frame's `colliders` (a new spawner restarts, a stopped
    /// simulation starts) and runs `frames` frames of `frame_time` seconds.
    pub fn advance(
        &mut self,
        settings: &Settings<S>,
        colliders: &[Collider<S>],
        canvas: &mut dyn Canvas,
        frame_time: f64,
        frames: u32,
    ) {
        if self.failed.is_some() {
            return;
        }
        self.run_setup(settings, colliders, canvas);
        let search = self.neighbour_search(settings.search);
        let Some(running) = &mut self.running else {
            return;
        };
        if running.gradient != settings.gradient {
            running.backend.set_gradient(&settings.gradient);
            running.gradient.clone_from(&settings.gradient);
        }
        running.backend.set_colliders(colliders);
        let params = settings.params;
        running.backend.set_field(self.field.then(|| FieldGrid::new(&params)));
        let mut capped = false;
        let mut error = None;
        for _ in 0..frames {
            let seen = running.backend.frame_stats();
            let plan = plan_substeps(&params, frame_time, seen.max_speed, seen.max_acceleration);
            capped |= plan.capped;
            let step = FluidParams {
                time_step: plan.dt,
                ..params
            };
            running.backend.set_params(&step, settings.render);
            running.backend.set_pass_profiling(settings.profile_passes);
            let due = running.lifetimes.take_due(self.simulated_time);
            if !due.is_empty() {
                running.backend.remove_ids(&due, EXPIRED_TALLY);
            }
            if let Err(e) = running.backend.run_frame(plan.count, search) {
                error = Some(e);
                break;
            }
            self.last_substeps = plan.count;
            self.simulated_time += plan.count as f64 * plan.dt;
            self.steps += plan.count as u64;
        }
        let overflows = running.backend.frame_stats().list_overflows;
        if let Some(e) = error {
            self.stop(canvas);
            return self.fail(e);
        }
        if overflows > 0 {
            self.warn_once(
                Warning::NeighbourOverflow,
                format!(
                    "{} '{}': particles with more than {} neighbours within smoothing_radius, or more \
                 than {} particles in the cells around them (the fluid is compressed far beyond its rest \
                 density, spawned too densely for target_density, or in a tank or a spawn region of a few \
                 cells): the extra neighbours are left out of those steps",
                    self.class,
                    self.name,
                    S::MAX_NEIGHBOURS,
                    S::MAX_VISITED
                ),
            );
        }
        if capped {
            self.warn_once(
                Warning::SubstepCap,
                format!(
                    "{} '{}': a frame needed more than max_substeps = {} adaptive substeps; the fluid now runs \
                 slower than real time",
                    self.class, self.name, params.max_substeps
                ),
            );
        }
    }

    /// Whether the running simulation is the one `settings` ask for (a new spawner or budget
    /// restarts it).
    fn runs_setup(&self, settings: &Settings<S>) -> bool {
        self.running
            .as_ref()
            .is_some_and(|r| r.spawn == settings.spawn && r.max_particles == settings.max_particles)
    }

    /// Restarts a simulation whose setup changed and starts a stopped one.
    fn run_setup(&mut self, settings: &Settings<S>, colliders: &[Collider<S>], canvas: &mut dyn Canvas) {
        if !self.runs_setup(settings) {
            self.stop(canvas);
            self.start(settings, colliders, canvas);
        }
    }

    /// The simulation now, or `None` while it is not running.
    pub fn state(&self) -> Option<SimState<S>> {
        let running = self.running.as_ref()?;
        let stats = running.backend.frame_stats();
        Some(SimState {
            particles: running.backend.state(),
            stats: super::FrameStats {
                max_speed: stats.max_speed,
                max_acceleration: stats.max_acceleration,
                ..Default::default()
            },
            simulated_time: self.simulated_time,
            steps: self.steps,
            lifetimes: running.lifetimes.clone(),
        })
    }

    /// Continues from `state` in the simulation `settings` ask for (started, or restarted, as the
    /// next frame would, a failure forgotten), and draws it; or refuses it, naming what is wrong,
    /// before anything changes.
    pub fn restore(
        &mut self,
        state: &SimState<S>,
        settings: &Settings<S>,
        colliders: &[Collider<S>],
        canvas: &mut dyn Canvas,
    ) -> Result<(), String> {
        let capacity = match &self.running {
            Some(r) if self.runs_setup(settings) => r.backend.capacity(),
            _ => self.budget(settings, settings.spawn.count() as usize),
        };
        state.check(capacity)?;
        if self.failed.take().is_some() {
            self.stop(canvas);
        }
        self.run_setup(settings, colliders, canvas);
        let Some(running) = &mut self.running else {
            return Err(self.failed.clone().unwrap_or_default());
        };
        running.backend.restore(&state.particles, state.stats)?;
        running.lifetimes = state.lifetimes.clone();
        self.simulated_time = state.simulated_time;
        self.steps = state.steps;
        running.backend.run_frame(0, settings.search)
    }

    /// `asked`, or the hash (with a warning naming neighbour_search) where brute force would
    /// search more than [`MAX_BRUTE_FORCE_PARTICLES`]: each of its passes is quadratic in the
    /// budget.
    fn neighbour_search(&mut self, asked: NeighbourSearch) -> NeighbourSearch {
        let budget = self.backend().map_or(0, |b| b.capacity());
        if asked != NeighbourSearch::BruteForce || budget <= MAX_BRUTE_FORCE_PARTICLES {
            return asked;
        }
        self.warn_once(
            Warning::BruteForceLimit,
            format!(
                "{} '{}': neighbour_search = BruteForce with {budget} particles, more than the \
                 {MAX_BRUTE_FORCE_PARTICLES} it searches (each of its passes visits every pair): searching with \
                 the hash instead",
                self.class, self.name
            ),
        );
        NeighbourSearch::Hash
    }

    fn start(&mut self, settings: &Settings<S>, colliders: &[Collider<S>], canvas: &mut dyn Canvas) {
        // Refuse before allocating: a tiny spacing in a big region asks for billions.
        let requested = settings.spawn.count();
        let max = max_particles::<S>(settings.force_cpu);
        if requested > max {
            return self.fail(format!(
                "the spawner asks for {requested} particles, more than the {max} this device allows"
            ));
        }
        if settings.max_particles > max as usize {
            return self.fail(format!(
                "max_particles = {} is more than the {max} this device allows",
                settings.max_particles
            ));
        }
        self.simulated_time = 0.0;
        self.steps = 0;
        let data = settings.spawn.spawn();
        let spawned = data.positions.len();
        if settings.max_particles != 0 && settings.max_particles < spawned {
            self.warn_once(
                Warning::Budget,
                format!(
                    "{} '{}': max_particles = {} is below the spawner's {spawned} particles: the budget is {spawned}",
                    self.class, self.name, settings.max_particles
                ),
            );
        }
        let count = self.budget(settings, spawned);
        let (mut backend, fallback) =
            match create_backend(&settings.params, settings.render, data, count, settings.force_cpu) {
                Ok(made) => made,
                Err(e) => return self.fail(e),
            };
        if let Some(reason) = fallback {
            self.warn_once(
                Warning::CpuFallback,
                format!(
                    "{} '{}': {reason}; running the CPU reference solver instead",
                    self.class, self.name
                ),
            );
        }
        let multimesh = canvas.show(count, &settings.render);
        if count > 0 {
            if let Err(e) = backend.attach_multimesh(multimesh) {
                canvas.hide();
                return self.fail(e);
            }
        }
        backend.set_gradient(&settings.gradient);
        backend.set_colliders(colliders);
        backend.set_params(&settings.params, settings.render);
        // Draw the spawn state before the first step.
        if let Err(e) = backend.run_frame(0, settings.search) {
            canvas.hide();
            return self.fail(e);
        }
        self.running = Some(Running {
            backend,
            spawn: settings.spawn.clone(),
            max_particles: settings.max_particles,
            gradient: settings.gradient.clone(),
            lifetimes: Lifetimes::default(),
        });
    }

    fn fail(&mut self, reason: String) {
        godot_error!("{} '{}' stopped: {reason}", self.class, self.name);
        self.failed = Some(reason);
    }
}
