//! The f64 CPU reference step: the same algorithm the GPU runs, generic over
//! the [`Space`], multi-threaded and bit-for-bit independent of the thread
//! count (every per-particle sum is done by one task, in the neighbour order).
//!
//! One file a concern: `forces` (the force-based step), `position_based` (the position-based
//! step), `tank_boundary` (the tank's walls), `diagnostics` (measures of the state) and
//! `state` (what a saved state holds, and restoring from it); the
//! long runs are the crate's integration tests (`core/tests/`).

use rayon::prelude::*;

use crate::collider::{angular_impulse, BodyPush, BodySum, Collider, NO_BODY};
use crate::hash::{NeighbourLists, NeighbourSearch, Neighbours};
use crate::kernels::{ball_fraction_table, wall_fraction_table, WALL_SAMPLES};
use crate::params::{FluidParams, Solver};
use crate::population::Population;
use crate::space::Space;
use crate::spawn::SpawnData;

mod diagnostics;
mod forces;
mod position_based;
mod state;
mod tank_boundary;

pub use position_based::{
    min_pair_distance, MAX_CORRECTION_FRACTION, MAX_PROJECTION_FRACTION, MIN_PAIR_DISTANCE_FRACTION, PAIR_OVERLAP_SHARE,
};
pub use state::ParticleState;

/// Floor for the density a pressure force is divided by.
pub const MIN_DENSITY: f64 = 1e-12;

/// Pairs closer than this fraction of `h` use
/// [`Space::coincident_direction`] instead of their offset's direction.
pub const COINCIDENT_FRACTION: f64 = 1e-6;

/// Particle state and the CPU SPH step.
#[derive(Clone, Debug)]
pub struct CpuSolver<S: Space> {
    positions: Vec<S::Vector>,
    velocities: Vec<S::Vector>,
    predicted: Vec<S::Vector>,
    densities: Vec<f64>,
    near_densities: Vec<f64>,
    /// Velocities being written by the force pass while the old ones are read.
    next_velocities: Vec<S::Vector>,
    /// Position-based solver: the constraint multipliers of the last iteration.
    lambdas: Vec<f64>,
    /// Position-based solver: the positions an iteration writes while the old ones are read.
    corrected: Vec<S::Vector>,
    neighbours: Neighbours<S>,
    /// The neighbours found by the step's first neighbour pass, walked by its later passes.
    lists: NeighbourLists,
    /// Particles of the last step whose neighbours did not all fit their list.
    list_overflows: u32,
    /// Particle-steps whose new state was not finite and was rejected.
    rejected: u64,
    /// Largest acceleration of the last step (length / time²).
    max_acceleration: f64,
    /// Position-based solver: the corrections the last step ran.
    last_iterations: u32,
    /// The shapes the particles cannot enter.
    colliders: Vec<Collider<S>>,
    /// Per body slot, what the fluid gave it since the last [`CpuSolver::take_body_pushes`].
    body_pushes: Vec<BodySum<S>>,
    /// The kernel's weight beyond a wall, by distance ([`wall_fraction_table`]).
    wall_table: [f64; WALL_SAMPLES],
    /// The kernel's weight inside a ball, by distance and radius ([`ball_fraction_table`]).
    ball_table: Vec<f64>,
    /// The live particles' ids and the budget.
    population: Population,
}

/// The unit direction from a particle of id `i` to its neighbour of id `j` at `offset` (of
/// length `d`, squared `d2`); for a pair closer than the coincident distance (squared:
/// `coincident2`), the deterministic, antisymmetric [`Space::coincident_direction`] instead of
/// 0/0. Ids, not slots: a particle's slot changes when others are removed.
fn pair_direction<S: Space>(i: u32, j: u32, offset: S::Vector, d: f64, d2: f64, coincident2: f64) -> S::Vector {
    if d2 < coincident2 {
        S::coincident_direction(i, j)
    } else {
        offset / d
    }
}

/// `v`, at most `max_speed` long: the speed limit both solvers apply each step.
fn clamp_speed<S: Space>(v: S::Vector, max_speed: f64) -> S::Vector {
    let speed = S::dot(v, v).sqrt();
    if speed > max_speed {
        v * (max_speed / speed)
    } else {
        v
    }
}

/// Records the impulse `j` given at `p` to `c`'s body, if the collider has one, and a contact
/// of a particle moving at `touching` (when it is one).
fn push_body<S: Space>(
    pushes: &mut Vec<BodyPush<S>>,
    c: &Collider<S>,
    p: S::Vector,
    j: S::Vector,
    touching: Option<S::Vector>,
) {
    if c.body != NO_BODY {
        let mut sum = BodySum {
            impulse: j,
            angular_impulse: angular_impulse(c, p, j),
            ..BodySum::default()
        };
        if let Some(v) = touching {
            (sum.contact_velocities, sum.contacts) = (v, 1.0);
        }
        pushes.push((c.body, sum));
    }
}

/// Acceleration from the pointer interaction at `x` (before `acceleration_scale`).
pub fn interaction_acceleration<S: Space>(params: &FluidParams<S>, x: S::Vector) -> S::Vector {
    let to_centre = params.interaction_point - x;
    let d = S::dot(to_centre, to_centre).sqrt();
    let radius = params.interaction_radius;
    if params.interaction_strength == 0.0 || d <= 0.0 || d >= radius {
        return S::splat(0.0);
    }
    to_centre * (params.interaction_strength * (1.0 - d / radius) / d)
}

impl<S: Space> CpuSolver<S> {
    /// A solver over the spawned particles, using the spatial hash, with no room for more.
    pub fn new(spawn: SpawnData<S>) -> Self {
        let n = spawn.positions.len();
        Self::with_capacity(spawn, n)
    }

    /// A solver over the spawned particles with room for `capacity` in all (at least the
    /// spawned count).
    pub fn with_capacity(spawn: SpawnData<S>, capacity: usize) -> Self {
        let n = spawn.positions.len();
        assert_eq!(n, spawn.velocities.len(), "one velocity per position");
        Self {
            predicted: spawn.positions.clone(),
            positions: spawn.positions,
            velocities: spawn.velocities,
            densities: vec![0.0; n],
            near_densities: vec![0.0; n],
            next_velocities: Vec::with_capacity(n),
            lambdas: vec![0.0; n],
            corrected: Vec::with_capacity(n),
            neighbours: Neighbours::new(NeighbourSearch::Hash),
            lists: NeighbourLists::default(),
            list_overflows: 0,
            rejected: 0,
            max_acceleration: 0.0,
            last_iterations: 0,
            colliders: Vec::new(),
            body_pushes: Vec::new(),
            wall_table: wall_fraction_table::<S>(),
            ball_table: ball_fraction_table::<S>(),
            population: Population::new(n, capacity.max(n)),
        }
    }

    /// The live particles' ids (by slot) and the counts of what came and went.
    pub fn population(&self) -> &Population {
        &self.population
    }

    /// Appends particles at `positions` with `velocities` after the live ones, as many as the
    /// budget has room for (the rest are dropped and counted). Returns how many were added.
    pub fn add_particles(&mut self, positions: &[S::Vector], velocities: &[S::Vector]) -> usize {
        self.append(positions, velocities, &vec![true; positions.len()])
    }

    /// As [`Self::add_particles`], but a particle closer than its `distances[k]` (0: not
    /// checked) to a live one is dropped and counted instead (see [`crate::placement`]).
    pub fn add_particles_clear_of_water(
        &mut self,
        positions: &[S::Vector],
        velocities: &[S::Vector],
        distances: &[f64],
    ) -> usize {
        let clear = crate::placement::clear_of::<S>(&self.positions, positions, distances);
        self.append(positions, velocities, &clear)
    }

    /// Appends the particles `keep` marks, as many as fit.
    fn append(&mut self, positions: &[S::Vector], velocities: &[S::Vector], keep: &[bool]) -> usize {
        assert_eq!(positions.len(), velocities.len(), "one velocity per position");
        let taken = self.population.append_kept(keep);
        let before = self.positions.len();
        for k in (0..taken.len()).filter(|&k| taken[k]) {
            self.positions.push(positions[k]);
            self.predicted.push(positions[k]);
            self.velocities.push(velocities[k]);
        }
        let n = self.positions.len();
        for array in [&mut self.densities, &mut self.near_densities, &mut self.lambdas] {
            array.resize(n, 0.0);
        }
        n - before
    }

    /// Counts `refused` particles as asked for and dropped (see [`Population::refuse`]).
    pub fn refuse_particles(&mut self, refused: usize) {
        self.population.refuse(refused);
    }

    /// Removes every particle whose position is inside one of `shapes` (a signed distance
    /// below 0), keeping the others in order. Returns how many left through each shape: a
    /// particle inside several counts for the first (as on the GPU).
    pub fn remove_inside(&mut self, shapes: &[Collider<S>]) -> Vec<usize> {
        let mut counts = vec![0; shapes.len()];
        let first = |x: S::Vector| shapes.iter().position(|c| c.distance(x) < 0.0);
        for &x in &self.positions {
            if let Some(k) = first(x) {
                counts[k] += 1;
            }
        }
        self.remove_where(|x| first(x).is_some());
        counts
    }

    /// Removes the particles whose ids are in `ranges`, keeping the others in order. Returns how
    /// many left.
    pub fn remove_ids(&mut self, ranges: &[std::ops::Range<u32>]) -> usize {
        let dead: Vec<bool> = (self.population.ids().iter())
            .map(|id| ranges.iter().any(|r| r.contains(id)))
            .collect();
        self.remove_marked(dead)
    }

    /// Removes every particle whose position `dead` is true of, keeping the others in order.
    /// Returns how many left.
    fn remove_where(&mut self, dead: impl Fn(S::Vector) -> bool) -> usize {
        let dead: Vec<bool> = self.positions.iter().map(|&x| dead(x)).collect();
        self.remove_marked(dead)
    }

    /// Removes the particles whose slot `dead` marks, keeping the others in order. Returns how
    /// many left.
    fn remove_marked(&mut self, dead: Vec<bool>) -> usize {
        if !dead.contains(&true) {
            return 0;
        }
        // The scratch arrays of a step are rewritten whole by the next one.
        for array in [&mut self.densities, &mut self.near_densities, &mut self.lambdas] {
            array.resize(dead.len(), 0.0);
        }
        self.population.remove(
            &dead,
            &mut [
                &mut self.positions,
                &mut self.velocities,
                &mut self.predicted,
                &mut self.densities,
                &mut self.near_densities,
                &mut self.lambdas,
            ],
        )
    }

    /// The shapes the particles cannot enter, from the next step on.
    pub fn set_colliders(&mut self, colliders: Vec<Collider<S>>) {
        self.colliders = colliders;
    }

    /// The shapes the particles cannot enter.
    pub fn colliders(&self) -> &[Collider<S>] {
        &self.colliders
    }

    /// What the fluid gave each body slot since the last call, which starts the sums again.
    pub fn take_body_pushes(&mut self) -> Vec<BodySum<S>> {
        std::mem::take(&mut self.body_pushes)
    }

    /// Adds what the particles gave the bodies, in particle order (the sums do not depend on
    /// the thread count).
    fn add_body_pushes(&mut self, pushes: Vec<Vec<BodyPush<S>>>) {
        for (body, sum) in pushes.into_iter().flatten() {
            let slot = body as usize;
            if self.body_pushes.len() <= slot {
                self.body_pushes.resize(slot + 1, BodySum::default());
            }
            self.body_pushes[slot].add(&sum);
        }
    }

    /// Chooses how neighbours are found (from the next step on).
    pub fn set_neighbour_search(&mut self, search: NeighbourSearch) {
        self.neighbours.set_search(search);
    }

    /// How neighbours are found.
    pub fn neighbour_search(&self) -> NeighbourSearch {
        self.neighbours.search()
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// Positions at the end of the last step.
    pub fn positions(&self) -> &[S::Vector] {
        &self.positions
    }

    /// Velocities at the end of the last step.
    pub fn velocities(&self) -> &[S::Vector] {
        &self.velocities
    }

    /// Predicted positions of the last step (where densities were measured).
    pub fn predicted_positions(&self) -> &[S::Vector] {
        &self.predicted
    }

    /// Densities of the last step (0 before the first step).
    pub fn densities(&self) -> &[f64] {
        &self.densities
    }

    /// Near densities of the last step (0 before the first step).
    pub fn near_densities(&self) -> &[f64] {
        &self.near_densities
    }

    /// Advances one frame: `params.substeps` steps of `params.time_step`.
    pub fn step_frame(&mut self, params: &FluidParams<S>) {
        for _ in 0..params.substeps {
            self.step(params, params.time_step);
        }
    }

    /// Position-based solver: the constraint multipliers (lambda) of the last iteration.
    pub fn lambdas(&self) -> &[f64] {
        &self.lambdas
    }

    /// Advances one substep of `dt` seconds with `params.solver`; with `params.open_bounds`,
    /// the particles outside the bounds leave first (as the GPU's sort puts them past the live).
    pub fn step(&mut self, params: &FluidParams<S>, dt: f64) {
        if params.open_bounds {
            let (lo, hi) = (params.bounds_min, params.bounds_max);
            self.remove_where(|x| (0..S::DIM).any(|a| x[a] < lo[a] || x[a] > hi[a]));
        }
        match params.solver {
            Solver::Forces => self.step_forces(params, dt),
            Solver::PositionBased => self.step_position_based(params, dt),
        }
    }

    /// Finds the neighbours of the predicted positions: the cells, and the lists the step's
    /// later passes walk.
    fn find_neighbours(&mut self, params: &FluidParams<S>) {
        self.neighbours.build(&self.predicted, params.smoothing_radius);
        self.list_overflows = self.lists.build(&self.neighbours, &self.predicted);
    }

    /// Step a: external acceleration and predicted positions.
    fn predict(&mut self, params: &FluidParams<S>, dt: f64) {
        let scale = params.acceleration_scale * dt;
        self.velocities
            .par_iter_mut()
            .zip(self.predicted.par_iter_mut())
            .zip(self.positions.par_iter())
            .for_each(|((v, p), &x)| {
                let a = params.gravity + interaction_acceleration(params, x);
                *v += a * scale;
                *p = x + *v * dt;
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::WATER_SPACING_2D;
    use crate::space::{Space2, Space3};
    use crate::spawn::{Amount, Region, SpawnSpec};
    use glam::{DVec2, DVec3};

    /// Water at rest in a `column` wide and high column at the left of the
    /// `tank`, on its floor (y grows down).
    fn dam_break(tank: DVec2, column: DVec2, seed: u64) -> (FluidParams<Space2>, CpuSolver<Space2>) {
        let params = FluidParams {
            bounds_max: tank,
            ..FluidParams::<Space2>::water()
        };
        let spec = SpawnSpec {
            regions: vec![Region {
                min: DVec2::new(0.0, tank.y - column.y),
                max: DVec2::new(column.x, tank.y),
            }],
            amount: Amount::Spacing(WATER_SPACING_2D),
            initial_velocity: DVec2::ZERO,
            jitter: 0.1 * WATER_SPACING_2D,
            seed,
        };
        (params, CpuSolver::new(spec.spawn()))
    }

    /// Parameters for a few particles near the origin: `h` 1, no gravity, rest density 0.
    pub(super) fn pair_params<S: Space>() -> FluidParams<S> {
        FluidParams {
            smoothing_radius: 1.0,
            // Rest density 0: the pair is compressed, so the pressure is positive.
            target_density: 0.0,
            particle_spacing: 0.5,
            pressure_multiplier: 3.0,
            near_pressure_multiplier: 0.5,
            viscosity_strength: 0.0,
            acceleration_scale: 1.0,
            particle_mass: 1.0,
            gravity: S::splat(0.0),
            bounds_min: S::splat(-10.0),
            bounds_max: S::splat(10.0),
            collision_damping: 0.5,
            collision_friction: 0.0,
            time_step: 0.01,
            substeps: 1,
            interaction_point: S::splat(0.0),
            interaction_radius: 1.0,
            interaction_strength: 0.0,
            max_speed: 1e6,
            adaptive_substeps: false,
            cfl_number: 0.4,
            max_substeps: 64,
            solver: Solver::Forces,
            iterations: 3,
            relaxation: 1.0,
            max_density_error: 0.0,
            wall_fill: 1.0,
            open_bounds: false,
        }
    }

    #[test]
    fn interaction_pulls_towards_the_point_inside_its_radius() {
        let params = FluidParams {
            interaction_point: DVec2::new(100.0, 100.0),
            interaction_radius: 50.0,
            interaction_strength: 200.0,
            ..FluidParams::<Space2>::water()
        };
        let a = interaction_acceleration(&params, DVec2::new(75.0, 100.0));
        assert!((a - DVec2::new(100.0, 0.0)).length() < 1e-12);
        assert_eq!(interaction_acceleration(&params, DVec2::new(100.0, 160.0)), DVec2::ZERO);
        assert_eq!(interaction_acceleration(&params, params.interaction_point), DVec2::ZERO);
    }

    fn bits<S: Space>(solver: &CpuSolver<S>) -> Vec<u64> {
        let vectors = solver.positions().iter().chain(solver.velocities());
        vectors
            .flat_map(|v| (0..S::DIM).map(move |a| v[a].to_bits()))
            .chain(solver.densities().iter().map(|d| d.to_bits()))
            .collect()
    }

    fn run_in_pool<S: Space>(
        threads: usize,
        params: &FluidParams<S>,
        mut solver: CpuSolver<S>,
        steps: usize,
    ) -> Vec<u64> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            for _ in 0..steps {
                solver.step(params, params.time_step);
            }
        });
        bits(&solver)
    }

    #[test]
    fn thread_count_does_not_change_the_result() {
        let (params, solver) = dam_break(DVec2::new(300.0, 200.0), DVec2::new(120.0, 150.0), 3);
        let one = run_in_pool(1, &params, solver.clone(), 40);
        let four = run_in_pool(4, &params, solver.clone(), 40);
        assert!(one == four, "2D state differs between 1 and 4 threads");
        let position_based = FluidParams {
            bounds_max: params.bounds_max,
            ..FluidParams::<Space2>::realtime()
        };
        let one = run_in_pool(1, &position_based, solver.clone(), 10);
        let four = run_in_pool(4, &position_based, solver, 10);
        assert!(one == four, "position-based 2D state differs between 1 and 4 threads");

        let params3 = FluidParams::<Space3> {
            smoothing_radius: 1.0,
            target_density: 8.0,
            pressure_multiplier: 20.0,
            near_pressure_multiplier: 1.0,
            viscosity_strength: 0.1,
            gravity: DVec3::new(0.0, -9.8, 0.0),
            bounds_min: DVec3::ZERO,
            bounds_max: DVec3::splat(4.0),
            time_step: 0.005,
            ..pair_params::<Space3>()
        };
        let spawn = SpawnSpec::<Space3> {
            regions: vec![Region {
                min: DVec3::ZERO,
                max: DVec3::new(2.0, 3.0, 2.0),
            }],
            amount: Amount::Count(600),
            initial_velocity: DVec3::new(1.0, 0.0, 0.0),
            jitter: 0.05,
            seed: 5,
        }
        .spawn();
        let solver3 = CpuSolver::new(spawn);
        let one = run_in_pool(1, &params3, solver3.clone(), 20);
        let four = run_in_pool(4, &params3, solver3, 20);
        assert!(one == four, "3D state differs between 1 and 4 threads");
    }

    fn check_hash_densities_match_brute_force<S: Space>(params: &FluidParams<S>, spawn: SpawnData<S>) {
        let mut hashed = CpuSolver::new(spawn.clone());
        let mut brute = CpuSolver::new(spawn);
        brute.set_neighbour_search(NeighbourSearch::BruteForce);
        hashed.step(params, params.time_step);
        brute.step(params, params.time_step);
        for (a, b) in hashed.densities().iter().zip(brute.densities()) {
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
        }
        for (a, b) in hashed.near_densities().iter().zip(brute.near_densities()) {
            assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
        }
    }

    #[test]
    fn hash_and_brute_force_give_the_same_densities() {
        let (params, solver) = dam_break(DVec2::new(300.0, 200.0), DVec2::new(150.0, 150.0), 8);
        let spawn = SpawnData {
            positions: solver.positions().to_vec(),
            velocities: solver.velocities().to_vec(),
        };
        check_hash_densities_match_brute_force(&params, spawn);
        let spawn3 = SpawnSpec::<Space3> {
            regions: vec![Region {
                min: DVec3::splat(-1.0),
                max: DVec3::new(1.0, 2.0, 1.5),
            }],
            amount: Amount::Spacing(0.4),
            initial_velocity: DVec3::ZERO,
            jitter: 0.1,
            seed: 2,
        }
        .spawn();
        let params3 = FluidParams::<Space3> {
            target_density: 15.0,
            bounds_min: DVec3::splat(-1.0),
            bounds_max: DVec3::splat(2.0),
            ..pair_params::<Space3>()
        };
        check_hash_densities_match_brute_force(&params3, spawn3);
    }
}
