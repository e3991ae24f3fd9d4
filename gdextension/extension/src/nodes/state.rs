//! Save and restore: `FluidState2D` / `FluidState3D`, resources holding a simulation's state
//! (its properties are exported, so `ResourceSaver` writes them to .tres or .res and
//! `ResourceLoader` reads them back), and the nodes' `get_state()` / `set_state()`, written once
//! over the dimension. Positions and velocities are stored as f64 (PackedFloat64Array, DIM
//! numbers per particle): the CPU solver runs in f64, and a state rounded to Godot's f32 vectors
//! would not continue bit for bit. Only the live particles are stored, in id order: free slots
//! hold nothing, and both backends order each step's work by id, not by slot.

use godot::classes::Resource;
use godot::prelude::*;
use sph_core::params::SolverPreset;
use sph_core::{FluidParams, Lifetimes, ParticleState, PopulationCounts, Space};

use super::core::{self, FluidNode};
use crate::sim::state::SimState;
use crate::sim::FrameStats;

/// Calls `$m!($($args)*, { the state's fields })`: the one list of the fields (besides
/// `dimension`) that a state resource exports and [`Saved`] holds.
macro_rules! with_state_fields {
    ($m:ident $($args:tt)*) => {
        $m!($($args)* {
            /// The particle spacing of the parameters the state was made with (px in 2D, m in 3D):
            /// a node whose parameters have another refuses the state.
            particle_spacing: f64,
            /// The live particles' positions in id order, in the node's local frame (px in 2D, m in
            /// 3D), as DIM numbers each (x, y or x, y, z) in f64.
            positions: PackedFloat64Array,
            /// Their velocities (px/s in 2D, m/s in 3D), DIM numbers each, in the same order.
            velocities: PackedFloat64Array,
            /// Their ids, ascending (0 to 4294967295).
            ids: PackedInt64Array,
            /// The simulated time at which each one's lifetime ends (s; an emitter's lifetime),
            /// in the same order; 0 for one that stays.
            leave_times: PackedFloat64Array,
            /// The id the next particle gets (above every id in `ids`).
            next_id: i64,
            /// Particles the spawner made since the start.
            spawned: i64,
            /// Particles asked for since the start (add_particles()).
            added: i64,
            /// Of those, the ones the budget had no room for.
            dropped: i64,
            /// Particles removed since the start; spawned + added - dropped - removed is the number of ids.
            removed: i64,
            /// Particle-substeps rejected since the start (get_rejected_count()).
            rejected: i64,
            /// Fluid seconds simulated since the start (s; get_simulated_time()).
            simulated_time: f64,
            /// Substeps run since the start.
            steps: i64,
            /// The latest frame's top speed (px/s in 2D, m/s in 3D), from which the next frame's
            /// adaptive substeps are planned.
            max_speed: f64,
            /// The latest frame's top acceleration (px/s² in 2D, m/s² in 3D), likewise.
            max_acceleration: f64,
        });
    };
}

/// A property's value as Godot stores it and in Rust (the engine's arrays exist only while
/// Godot runs; the checks are plain Rust).
pub trait Property {
    /// The value in Rust.
    type Rust;
    /// This value in Rust.
    fn to_rust(&self) -> Self::Rust;
    /// `value` as Godot stores it.
    fn from_rust(value: Self::Rust) -> Self;
}

/// Numbers are the same in both.
macro_rules! plain_property {
    ($($t:ty),*) => {
        $(impl Property for $t {
            type Rust = $t;
            fn to_rust(&self) -> $t {
                *self
            }
            fn from_rust(value: $t) -> $t {
                value
            }
        })*
    };
}
plain_property!(f64, i64);

impl Property for PackedFloat64Array {
    type Rust = Vec<f64>;
    fn to_rust(&self) -> Vec<f64> {
        self.to_vec()
    }
    fn from_rust(value: Vec<f64>) -> Self {
        value.as_slice().into()
    }
}

impl Property for PackedInt64Array {
    type Rust = Vec<i64>;
    fn to_rust(&self) -> Vec<i64> {
        self.to_vec()
    }
    fn from_rust(value: Vec<i64>) -> Self {
        value.as_slice().into()
    }
}

/// The struct of a state resource's properties in Rust.
macro_rules! saved_struct {
    ({ $( $(#[doc = $doc:literal])* $field:ident : $ty:ty, )* }) => {
        /// A state resource's properties in Rust, whichever its dimension.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct Saved {
            /// 2 or 3.
            pub dimension: i64,
            $( $(#[doc = $doc])* pub $field: <$ty as Property>::Rust, )*
        }
    };
}

with_state_fields!(saved_struct);

/// A state resource class of dimension `$dim`.
macro_rules! state_class {
    ($class:ident, $dim:literal, $about:literal, { $( $(#[doc = $doc:literal])* $field:ident : $ty:ty, )* }) => {
        #[doc = $about]
        #[derive(GodotClass)]
        #[class(tool, init, base = Resource)]
        pub struct $class {
            /// The dimension of the simulation the state was taken from.
            #[export]
            #[init(val = $dim)]
            dimension: i64,
            $( $(#[doc = $doc])* #[export] $field: $ty, )*
        }

        impl $class {
            /// Its properties.
            pub fn saved(&self) -> Saved {
                Saved {
                    dimension: self.dimension,
                    $( $field: self.$field.to_rust(), )*
                }
            }

            /// A resource holding `saved`.
            pub fn from_saved(saved: Saved) -> Gd<Self> {
                Gd::from_object($class {
                    dimension: saved.dimension,
                    $( $field: Property::from_rust(saved.$field), )*
                })
            }
        }
    };
}

with_state_fields!(state_class FluidState2D, 2, "A FluidSimulation2D's state, from get_state(): the live particles, what came and went, and the simulated time. Save it with ResourceSaver (.tres or .res); set_state() on a node with the same parameters continues from it.",);
with_state_fields!(state_class FluidState3D, 3, "A FluidSimulation3D's state, from get_state(): the live particles, what came and went, and the simulated time. Save it with ResourceSaver (.tres or .res); set_state() on a node with the same parameters continues from it.",);

/// The properties of `state`, if it is a state resource.
fn saved_of(state: Gd<Resource>) -> Result<Saved, String> {
    let state = match state.try_cast::<FluidState2D>() {
        Ok(s) => return Ok(s.bind().saved()),
        Err(other) => other,
    };
    match state.try_cast::<FluidState3D>() {
        Ok(s) => Ok(s.bind().saved()),
        Err(other) => Err(format!("a {} is not a FluidState2D or FluidState3D", other.get_class())),
    }
}

/// `saved` as the state of dimension `S`, or what is wrong with its arrays and numbers.
fn parse<S: Space>(saved: &Saved) -> Result<SimState<S>, String> {
    if saved.dimension != S::DIM as i64 {
        return Err(format!(
            "the state is of a {}D simulation, this node is {}D",
            saved.dimension,
            S::DIM
        ));
    }
    let vectors = |name: &str, numbers: &[f64]| {
        if !numbers.len().is_multiple_of(S::DIM) {
            return Err(format!(
                "{name} holds {} numbers, not {} per particle",
                numbers.len(),
                S::DIM
            ));
        }
        Ok(numbers
            .chunks_exact(S::DIM)
            .map(|c| {
                let mut v = S::Vector::default();
                for (axis, &x) in c.iter().enumerate() {
                    v[axis] = x;
                }
                v
            })
            .collect::<Vec<_>>())
    };
    let count = |name: &str, value: i64| u64::try_from(value).map_err(|_| format!("{name} = {value} is negative"));
    let id = |name: String, value: i64| {
        u32::try_from(value).map_err(|_| format!("{name} = {value} is not an id (0 to {})", u32::MAX))
    };
    let ids = saved
        .ids
        .iter()
        .enumerate()
        .map(|(i, &v)| id(format!("ids[{i}]"), v))
        .collect::<Result<Vec<_>, _>>()?;
    let lifetimes = Lifetimes::from_leave_times(&ids, &saved.leave_times)?;
    Ok(SimState {
        particles: ParticleState {
            positions: vectors("positions", &saved.positions)?,
            velocities: vectors("velocities", &saved.velocities)?,
            ids,
            next_id: id("next_id".to_owned(), saved.next_id)?,
            counts: PopulationCounts {
                spawned: count("spawned", saved.spawned)?,
                added: count("added", saved.added)?,
                dropped: count("dropped", saved.dropped)?,
                removed: count("removed", saved.removed)?,
            },
            rejected: count("rejected", saved.rejected)?,
        },
        stats: FrameStats {
            max_speed: saved.max_speed,
            max_acceleration: saved.max_acceleration,
            ..FrameStats::default()
        },
        simulated_time: saved.simulated_time,
        steps: count("steps", saved.steps)?,
        lifetimes,
    })
}

/// `state` as a resource's properties, made with `particle_spacing`.
fn save<S: Space>(state: &SimState<S>, particle_spacing: f64) -> Saved {
    let numbers =
        |vectors: &[S::Vector]| -> Vec<f64> { vectors.iter().flat_map(|v| (0..S::DIM).map(|a| v[a])).collect() };
    let p = &state.particles;
    let signed = |n: u64| i64::try_from(n).unwrap_or(i64::MAX);
    Saved {
        dimension: S::DIM as i64,
        particle_spacing,
        positions: numbers(&p.positions),
        velocities: numbers(&p.velocities),
        ids: p.ids.iter().map(|&id| id as i64).collect(),
        leave_times: state.lifetimes.leave_times(&p.ids),
        next_id: p.next_id as i64,
        spawned: signed(p.counts.spawned),
        added: signed(p.counts.added),
        dropped: signed(p.counts.dropped),
        removed: signed(p.counts.removed),
        rejected: signed(p.rejected),
        simulated_time: state.simulated_time,
        steps: signed(state.steps),
        max_speed: state.stats.max_speed,
        max_acceleration: state.stats.max_acceleration,
    }
}

/// Why a state made with `spacing` whose particles are `state`'s cannot continue under
/// `params`, if it cannot: another particle spacing, or particles outside the tank (by more
/// than a smoothing radius, more than a step moves one past an open side).
fn check_setup<S: Space>(state: &SimState<S>, spacing: f64, params: &FluidParams<S>) -> Result<(), String> {
    // Written so that a NaN spacing differs too.
    let same = (spacing - params.particle_spacing).abs() <= 1e-9 * params.particle_spacing;
    if !same {
        return Err(format!(
            "the state was made with particle_spacing = {spacing}, this node's parameters have {}",
            params.particle_spacing
        ));
    }
    let margin = params.smoothing_radius;
    let (lo, hi) = (params.bounds_min, params.bounds_max);
    let outside = |x: &S::Vector| (0..S::DIM).any(|a| !(x[a] >= lo[a] - margin && x[a] <= hi[a] + margin));
    match state.particles.positions.iter().position(outside) {
        Some(i) => Err(format!(
            "positions[{i}] = {:?} is outside the bounds",
            state.particles.positions[i]
        )),
        None => Ok(()),
    }
}

/// The node's state, or `None` (with an error) while it is not running.
pub fn get_state<N: FluidNode>(node: &mut N) -> Option<Saved>
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let s = core::settings(node);
    let core = node.core();
    match core.driver.state() {
        Some(state) => Some(save(&state, s.sim.params.particle_spacing)),
        None => {
            godot_error!(
                "{}.get_state: the simulation is not running (it starts on the first physics frame or step()): null",
                core.names().node
            );
            None
        }
    }
}

/// Continues from `state` (see the generated `set_state`), or refuses it with an error naming
/// what is wrong and leaves the simulation as it was.
pub fn set_state<N: FluidNode>(node: &mut N, state: Option<Gd<Resource>>)
where
    FluidParams<N::Space>: Default + SolverPreset,
{
    let s = core::settings(node);
    let colliders = core::colliders(node, &s);
    core::note_emitters(node);
    let class = node.core().names().node;
    let parsed = state
        .ok_or_else(|| "the state is null".to_owned())
        .and_then(saved_of)
        .and_then(|saved| {
            let state = parse::<N::Space>(&saved)?;
            state.particles.check()?;
            check_setup(&state, saved.particle_spacing, &s.sim.params)?;
            Ok(state)
        });
    let mut result = Ok(());
    match parsed {
        Ok(state) => node.with_canvas(&s, |core, canvas| {
            result = core.driver.restore(&state, &s.sim, &colliders, canvas);
        }),
        Err(why) => result = Err(why),
    }
    if let Err(why) = result {
        godot_error!("{class}.set_state: {why}; the simulation is left as it was");
    }
}

/// The `#[func]`s of saving and restoring on the fluid node `$node` with its state class.
macro_rules! state_api {
    ($node:ident, $state:ident) => {
        #[godot_api(secondary)]
        impl $node {
            /// The simulation now, as a resource to save with ResourceSaver (.tres or .res): the live
            /// particles' positions, velocities and ids, what came and went, the simulated time and
            /// what the next frame's substeps are planned from. Particles given to add_particles() or
            /// remove_particles_in() since the last frame are not in it yet. Reads the GPU back (a
            /// stall). Null, with an error, while the simulation is not running.
            #[func]
            fn get_state(&mut self) -> Option<Gd<$state>> {
                crate::nodes::state::get_state(self).map($state::from_saved)
            }

            /// Continues from `state` (from get_state(), saved and loaded or not), starting the
            /// simulation if it is not running; on the CPU backend the run goes on bit for bit as the
            /// one it was taken from. A state of the other dimension, made with another particle
            /// spacing, with more particles than the budget (max_particles) or with malformed arrays
            /// (lengths that differ, a value not finite, ids out of order) is refused with an error
            /// naming the problem, and the simulation is left as it was.
            #[func]
            fn set_state(&mut self, state: Option<Gd<godot::classes::Resource>>) {
                crate::nodes::state::set_state(self, state);
            }
        }
    };
}
pub(crate) use state_api;

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sph_core::Space2;

    fn two() -> SimState<Space2> {
        SimState {
            particles: ParticleState {
                positions: vec![DVec2::new(1.0 / 3.0, 2.0), DVec2::new(3.0, 4.0e-17)],
                velocities: vec![DVec2::new(-0.1, 7.0); 2],
                ids: vec![4, u32::MAX - 1],
                next_id: u32::MAX,
                counts: PopulationCounts {
                    spawned: 2,
                    added: 4,
                    dropped: 1,
                    removed: 3,
                },
                rejected: 9,
            },
            stats: FrameStats {
                max_speed: 12.5,
                max_acceleration: 980.0,
                ..FrameStats::default()
            },
            simulated_time: 1.25,
            steps: 75,
            lifetimes: Lifetimes::from_leave_times(&[4, u32::MAX - 1], &[0.0, 2.5]).unwrap(),
        }
    }

    #[test]
    fn a_saved_state_parses_back_exactly() {
        let state = two();
        let saved = save(&state, 6.4);
        assert_eq!(saved.positions.len(), 4);
        assert_eq!(parse::<Space2>(&saved), Ok(state));
    }

    #[test]
    fn malformed_properties_are_named() {
        let base = save(&two(), 6.4);
        let mut wrong_dimension = base.clone();
        wrong_dimension.dimension = 3;
        let mut odd = base.clone();
        odd.velocities.push(1.0);
        let mut negative = base.clone();
        negative.ids[0] = -1;
        let mut removed = base.clone();
        removed.removed = -2;
        for (saved, expected) in [
            (wrong_dimension, "the state is of a 3D simulation, this node is 2D"),
            (odd, "velocities holds 5 numbers, not 2 per particle"),
            (negative, "ids[0] = -1 is not an id"),
            (removed, "removed = -2 is negative"),
        ] {
            let why = parse::<Space2>(&saved).unwrap_err();
            assert!(why.contains(expected), "{why}");
        }
    }

    #[test]
    fn a_state_of_another_setup_is_refused() {
        let state = two();
        let params = FluidParams::<Space2> {
            bounds_max: DVec2::new(100.0, 100.0),
            ..FluidParams::<Space2>::water()
        };
        let spacing = params.particle_spacing;
        assert_eq!(check_setup(&state, spacing, &params), Ok(()));
        let why = check_setup(&state, 2.0 * spacing, &params).unwrap_err();
        assert!(why.contains("made with particle_spacing = 12.8"), "{why}");
        let mut far = state;
        far.particles.positions[1].x = 200.0;
        let why = check_setup(&far, spacing, &params).unwrap_err();
        assert!(
            why.contains("positions[1]") && why.contains("outside the bounds"),
            "{why}"
        );
    }
}
