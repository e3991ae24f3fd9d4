//! The f64 CPU reference step: the same algorithm the GPU runs, generic over
//! the [`Space`], multi-threaded and bit-for-bit independent of the thread
//! count (every per-particle sum is done by one task, in the neighbour order).

use rayon::prelude::*;

use crate::collider::{angular_impulse, constrain_move, respond, BodyPush, BodySum, Collider, ColliderScale, NO_BODY};
use crate::hash::{NeighbourLists, NeighbourSearch, Neighbours};
use crate::kernels::{ball_fraction_table, wall_fraction, wall_fraction_table, Kernels, WALL_SAMPLES};
use crate::params::{FluidParams, Solver};
use crate::space::Space;
use crate::spawn::SpawnData;

/// Floor for the density a pressure force is divided by.
pub const MIN_DENSITY: f64 = 1e-12;

/// Pairs closer than this fraction of `h` use
/// [`Space::coincident_direction`] instead of their offset's direction.
pub const COINCIDENT_FRACTION: f64 = 1e-6;

/// Position-based solver: the longest move one iteration gives a particle, as a fraction of
/// `h`. Jacobi iterations overshoot where many compressed neighbours push at once (a splash
/// into a corner); without this cap that overshoot becomes a velocity of tens of `h` per second.
pub const MAX_CORRECTION_FRACTION: f64 = 0.1;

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
    /// The shapes the particles cannot enter.
    colliders: Vec<Collider<S>>,
    /// Per body slot, what the fluid gave it since the last [`CpuSolver::take_body_pushes`].
    body_pushes: Vec<BodySum<S>>,
    /// The kernel's weight beyond a wall, by distance ([`wall_fraction_table`]).
    wall_table: [f64; WALL_SAMPLES],
    /// The kernel's weight inside a ball, by distance and radius ([`ball_fraction_table`]).
    ball_table: Vec<f64>,
}

/// The unit direction from a particle `i` to its neighbour `j` at `offset` (of length `d`,
/// squared `d2`); for a pair closer than the coincident distance (squared: `coincident2`), the
/// deterministic, antisymmetric [`Space::coincident_direction`] instead of 0/0.
fn pair_direction<S: Space>(i: usize, j: usize, offset: S::Vector, d: f64, d2: f64, coincident2: f64) -> S::Vector {
    if d2 < coincident2 {
        S::coincident_direction(i as u32, j as u32)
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

/// The colliders whose surface is within `h` of `p`, with what each adds to the particle's
/// density constraint ([`Collider::wall_term`]: its share of a full neighbourhood, and the
/// share's gradient).
fn colliders_within<'a, S: Space>(
    colliders: &'a [Collider<S>],
    (wall, ball): (&'a [f64; WALL_SAMPLES], &'a [f64]),
    p: S::Vector,
    h: f64,
) -> impl Iterator<Item = (&'a Collider<S>, f64, S::Vector)> + 'a {
    colliders.iter().filter(move |c| c.near(p, p, h)).filter_map(move |c| {
        c.wall_term(wall, ball, p, h)
            .map(|(share, gradient)| (c, share, gradient))
    })
}

/// What the tank's walls within `h` of `p` add to its density constraint, as the colliders'
/// term does (fluid at rest beyond each, counted `wall_fill` times): the sum of their shares of
/// a full neighbourhood, and its gradient (each wall's normal into the tank times its slope),
/// as the GPU's `tank_walls`. Without them the fluid near the floor and the walls lacks
/// neighbours, and is squeezed until it counts as dense enough: a settled column of the 3D
/// realtime preset filled half its spawn's height.
fn tank_walls<S: Space>(params: &FluidParams<S>, wall: &[f64; WALL_SAMPLES], p: S::Vector, h: f64) -> (f64, S::Vector) {
    let (mut share, mut gradient) = (0.0, S::splat(0.0));
    if params.wall_fill <= 0.0 {
        return (share, gradient);
    }
    for axis in 0..S::DIM {
        for (sign, d) in [
            (1.0, p[axis] - params.bounds_min[axis]),
            (-1.0, params.bounds_max[axis] - p[axis]),
        ] {
            let d = d.max(0.0);
            if d < h {
                let (fraction, slope) = wall_fraction(wall, d, h);
                share += fraction;
                gradient[axis] += sign * slope;
            }
        }
    }
    (share * params.wall_fill, gradient * params.wall_fill)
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
    /// A solver over the spawned particles, using the spatial hash.
    pub fn new(spawn: SpawnData<S>) -> Self {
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
            colliders: Vec::new(),
            body_pushes: Vec::new(),
            wall_table: wall_fraction_table::<S>(),
            ball_table: ball_fraction_table::<S>(),
        }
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

    /// Advances one substep of `dt` seconds with `params.solver`.
    pub fn step(&mut self, params: &FluidParams<S>, dt: f64) {
        match params.solver {
            Solver::Forces => self.step_forces(params, dt),
            Solver::PositionBased => self.step_position_based(params, dt),
        }
    }

    /// Particles of the last step with more neighbours within `h` than their list holds
    /// ([`Space::MAX_NEIGHBOURS`]; the later passes of that step left the extra ones out).
    pub fn list_overflows(&self) -> u32 {
        self.list_overflows
    }

    /// Finds the neighbours of the predicted positions: the cells, and the lists the step's
    /// later passes walk.
    fn find_neighbours(&mut self, params: &FluidParams<S>) {
        self.neighbours.build(&self.predicted, params.smoothing_radius);
        self.list_overflows = self.lists.build(&self.neighbours, &self.predicted);
    }

    /// One force-based substep (the seed's eqs. 1-8).
    fn step_forces(&mut self, params: &FluidParams<S>, dt: f64) {
        self.predict(params, dt);
        self.find_neighbours(params);
        self.compute_densities(params);
        self.apply_forces(params, dt);
        self.integrate(params, dt);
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

    /// Step c: density and near density at the predicted positions.
    fn compute_densities(&mut self, params: &FluidParams<S>) {
        let kernels = Kernels::<S>::new(params.smoothing_radius);
        let (neighbours, predicted) = (&self.neighbours, &self.predicted);
        let m = params.particle_mass;
        (0..predicted.len())
            .into_par_iter()
            .map(|i| {
                let (mut rho, mut near) = (0.0, 0.0);
                neighbours.for_each(predicted, i, |_, _, d2| {
                    let d = d2.sqrt();
                    rho += kernels.spiky2(d);
                    near += kernels.spiky3(d);
                });
                (m * rho, m * near)
            })
            .unzip_into_vecs(&mut self.densities, &mut self.near_densities);
    }

    /// Pressure force and viscosity sum on particle `i` (steps d and e).
    fn forces_on(&self, params: &FluidParams<S>, kernels: &Kernels<S>, i: usize) -> (S::Vector, S::Vector) {
        let h = params.smoothing_radius;
        let coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
        let pressure = |k: usize| params.pressure_multiplier * (self.densities[k] - params.target_density);
        let near_pressure = |k: usize| params.near_pressure_multiplier * self.near_densities[k];
        let (p_i, pn_i, v_i) = (pressure(i), near_pressure(i), self.velocities[i]);
        let mut force = S::splat(0.0);
        let mut viscosity = S::splat(0.0);
        self.lists.for_each::<S>(&self.predicted, i, h, |j, offset, d2| {
            if j == i {
                return;
            }
            let d = d2.sqrt();
            let dir = pair_direction::<S>(i, j, offset, d, d2, coincident2);
            let shared = kernels.spiky2_derivative(d) * (p_i + pressure(j)) * 0.5
                + kernels.spiky3_derivative(d) * (pn_i + near_pressure(j)) * 0.5;
            force += dir * shared;
            viscosity += (self.velocities[j] - v_i) * kernels.poly6(d);
        });
        (force, viscosity)
    }

    /// Step e: pressure and viscosity, reading the predicted velocities of
    /// every particle and writing new ones (Jacobi).
    fn apply_forces(&mut self, params: &FluidParams<S>, dt: f64) {
        let kernels = Kernels::<S>::new(params.smoothing_radius);
        let mut next = std::mem::take(&mut self.next_velocities);
        let this = &*self;
        let mut accelerations = Vec::new();
        (0..this.len())
            .into_par_iter()
            .map(|i| {
                let (force, viscosity) = this.forces_on(params, &kernels, i);
                let a = force / this.densities[i].max(MIN_DENSITY);
                let dv = a * params.acceleration_scale + viscosity * params.viscosity_strength;
                // The whole acceleration of the step, gravity and the interaction included, for
                // the adaptive bound.
                let body = params.gravity + interaction_acceleration(params, this.positions[i]);
                let total = dv + body * params.acceleration_scale;
                (this.velocities[i] + dv * dt, S::dot(total, total))
            })
            .unzip_into_vecs(&mut next, &mut accelerations);
        self.max_acceleration = accelerations.into_iter().fold(0.0, f64::max).sqrt();
        self.next_velocities = std::mem::replace(&mut self.velocities, next);
    }

    /// Step f: clamp the speed, move, and keep inside the bounds. A particle whose new state is
    /// not finite keeps its position and stops (the step is rejected for it, and counted).
    fn integrate(&mut self, params: &FluidParams<S>, dt: f64) {
        let damping = params.collision_damping;
        let colliders = &self.colliders;
        let scale = ColliderScale::new(params.smoothing_radius);
        let bounds = (params.bounds_min, params.bounds_max);
        let (rejected, pushes): (Vec<u64>, Vec<Vec<BodyPush<S>>>) = self
            .positions
            .par_iter_mut()
            .zip(self.velocities.par_iter_mut())
            .map(|(x, v)| {
                let mut pushes = Vec::new();
                let mut nv = clamp_speed::<S>(*v, params.max_speed);
                let mut nx = *x + nv * dt;
                if !colliders.is_empty() {
                    nx = constrain_move(colliders, scale, bounds, dt, *x, nx, |_, _, _| {});
                    nv = respond(
                        colliders,
                        scale,
                        nx,
                        nv,
                        damping,
                        params.collision_friction,
                        |c, dv, after| {
                            push_body(&mut pushes, c, nx, dv * -params.particle_mass, Some(after));
                        },
                    );
                }
                for axis in 0..S::DIM {
                    if nx[axis] < params.bounds_min[axis] {
                        nx[axis] = params.bounds_min[axis];
                        nv[axis] = nv[axis].abs() * damping;
                    } else if nx[axis] > params.bounds_max[axis] {
                        nx[axis] = params.bounds_max[axis];
                        nv[axis] = -nv[axis].abs() * damping;
                    }
                }
                if !(S::dot(nx, nx).is_finite() && S::dot(nv, nv).is_finite()) {
                    *v = S::splat(0.0);
                    return (1, Vec::new());
                }
                (*x, *v) = (nx, nv);
                (0, pushes)
            })
            .unzip();
        self.rejected += rejected.iter().sum::<u64>();
        self.add_body_pushes(pushes);
    }

    /// One position-based step (Macklin & Müller 2013, Jacobi): predict, find neighbours once,
    /// then `iterations` times compute each particle's density constraint multiplier and move
    /// every particle by its neighbours' multipliers (kept inside the bounds); the velocity is
    /// the distance moved over `dt`, then smoothed by viscosity (the seed's eq. 7 term). The
    /// density kernel and its gradient are the seed's spiky² (eq. 1).
    fn step_position_based(&mut self, params: &FluidParams<S>, dt: f64) {
        self.predict(params, dt);
        self.find_neighbours(params);
        let kernels = Kernels::<S>::new(params.smoothing_radius);
        for iteration in 0..params.iterations {
            self.compute_lambdas(params, &kernels, iteration == 0);
            self.correct_positions(params, &kernels, dt);
        }
        self.finish_position_based(params, &kernels, dt);
    }

    /// Density and constraint multiplier `lambda_i = -C_i / (sum_k |grad_k C_i|^2 + eps)` at the
    /// current iterate, with `C_i = max(rho_i / rho0 - 1, 0)` (only compression is corrected, so
    /// the free surface does not clump). The first iteration walks the cells (as the GPU's,
    /// which builds the lists there), later ones the lists.
    fn compute_lambdas(&mut self, params: &FluidParams<S>, kernels: &Kernels<S>, first: bool) {
        let (neighbours, lists, positions) = (&self.neighbours, &self.lists, &self.predicted);
        let (colliders, wall, ball) = (&self.colliders, &self.wall_table, &self.ball_table);
        let h = params.smoothing_radius;
        let coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
        let m = params.particle_mass;
        let rho0 = params.target_density.max(MIN_DENSITY);
        let scale = m / rho0;
        let eps = params.relaxation / (h * h);
        (0..positions.len())
            .into_par_iter()
            .map(|i| {
                let mut rho = 0.0;
                let mut grad_i = S::splat(0.0);
                let mut sum_sq = 0.0;
                let mut visit = |j: usize, offset: S::Vector, d2: f64| {
                    let d = d2.sqrt();
                    rho += kernels.spiky2(d);
                    if j != i {
                        let dir = pair_direction::<S>(i, j, offset, d, d2, coincident2);
                        let g = scale * kernels.spiky2_derivative(d);
                        grad_i -= dir * g;
                        sum_sq += g * g;
                    }
                };
                if first {
                    neighbours.for_each(positions, i, &mut visit);
                } else {
                    lists.for_each::<S>(positions, i, h, &mut visit);
                }
                let mut rho = m * rho;
                // A collider within h fills the neighbourhood it takes, as fluid at rest would.
                for (_, share, gradient) in colliders_within(colliders, (wall, ball), positions[i], h) {
                    rho += rho0 * share;
                    grad_i += gradient;
                }
                let (share, gradient) = tank_walls(params, wall, positions[i], h);
                rho += rho0 * share;
                grad_i += gradient;
                let c = (rho / rho0 - 1.0).max(0.0);
                (rho, -c / (sum_sq + S::dot(grad_i, grad_i) + eps))
            })
            .unzip_into_vecs(&mut self.densities, &mut self.lambdas);
        self.near_densities.iter_mut().for_each(|n| *n = 0.0);
    }

    /// Moves each particle by `-(m / rho0) sum_j (lambda_i + lambda_j) W'(d) dir_ij`, at most
    /// [`MAX_CORRECTION_FRACTION`] `h`, reading the old iterate (Jacobi), and keeps it inside the
    /// bounds.
    fn correct_positions(&mut self, params: &FluidParams<S>, kernels: &Kernels<S>, dt: f64) {
        let (lists, positions, lambdas) = (&self.lists, &self.predicted, &self.lambdas);
        let (starts, colliders, wall) = (&self.positions, &self.colliders, &self.wall_table);
        let ball = &self.ball_table;
        let scale = ColliderScale::new(params.smoothing_radius);
        let h = params.smoothing_radius;
        let coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
        let rest_volume = params.particle_mass / params.target_density.max(MIN_DENSITY);
        let max_correction = MAX_CORRECTION_FRACTION * h;
        let momentum = params.particle_mass / dt;
        let (corrected, pushes): (Vec<S::Vector>, Vec<Vec<BodyPush<S>>>) = (0..positions.len())
            .into_par_iter()
            .map(|i| {
                let mut dp = S::splat(0.0);
                lists.for_each::<S>(positions, i, h, |j, offset, d2| {
                    if j == i {
                        return;
                    }
                    let d = d2.sqrt();
                    let dir = pair_direction::<S>(i, j, offset, d, d2, coincident2);
                    dp -= dir * ((lambdas[i] + lambdas[j]) * rest_volume * kernels.spiky2_derivative(d));
                });
                // The colliders' part of the constraint: lambda times its gradient, away from
                // each wall; what a wall pushes the particle by, the particle pushes it back.
                let mut walls = Vec::new();
                for (c, _, gradient) in colliders_within(colliders, (wall, ball), positions[i], h) {
                    let push = gradient * lambdas[i];
                    dp += push;
                    walls.push((c, push));
                }
                dp += tank_walls(params, wall, positions[i], h).1 * lambdas[i];
                let len = S::dot(dp, dp).sqrt();
                let kept = if len > max_correction {
                    max_correction / len
                } else {
                    1.0
                };
                dp = dp * kept;
                let mut p = positions[i] + dp;
                for axis in 0..S::DIM {
                    p[axis] = p[axis].clamp(params.bounds_min[axis], params.bounds_max[axis]);
                }
                let mut pushes = Vec::new();
                for (c, push) in walls {
                    push_body(&mut pushes, c, positions[i], push * (-kept * momentum), None);
                }
                if !colliders.is_empty() {
                    // Swept from the step's start, which every earlier step left outside.
                    let bounds = (params.bounds_min, params.bounds_max);
                    p = constrain_move(colliders, scale, bounds, dt, starts[i], p, |c, at, taken| {
                        push_body(&mut pushes, c, at, taken * momentum, None);
                    });
                }
                (p, pushes)
            })
            .unzip();
        self.corrected = corrected;
        self.add_body_pushes(pushes);
        std::mem::swap(&mut self.predicted, &mut self.corrected);
    }

    /// Velocities from the distance moved, viscosity (Jacobi), the speed clamp and the wall
    /// bounce; a particle whose new state is not finite keeps its position and stops (counted).
    fn finish_position_based(&mut self, params: &FluidParams<S>, kernels: &Kernels<S>, dt: f64) {
        let moved: Vec<S::Vector> = self
            .predicted
            .par_iter()
            .zip(self.positions.par_iter())
            .map(|(&p, &x)| (p - x) / dt)
            .collect();
        let (lists, positions, colliders) = (&self.lists, &self.predicted, &self.colliders);
        let scale = ColliderScale::new(params.smoothing_radius);
        let h = params.smoothing_radius;
        let viscous = params.viscosity_strength != 0.0;
        type NewState<S> = Option<(<S as Space>::Vector, <S as Space>::Vector)>;
        let (new_states, pushes): (Vec<NewState<S>>, Vec<Vec<BodyPush<S>>>) = (0..positions.len())
            .into_par_iter()
            .map(|i| {
                let mut v = moved[i];
                if viscous {
                    let mut viscosity = S::splat(0.0);
                    lists.for_each::<S>(positions, i, h, |j, _, d2| {
                        if j != i {
                            viscosity += (moved[j] - moved[i]) * kernels.poly6(d2.sqrt());
                        }
                    });
                    v += viscosity * (params.viscosity_strength * dt);
                }
                let mut v = clamp_speed::<S>(v, params.max_speed);
                let p = positions[i];
                let mut pushes = Vec::new();
                if !colliders.is_empty() {
                    let (damping, friction) = (params.collision_damping, params.collision_friction);
                    v = respond(colliders, scale, p, v, damping, friction, |c, dv, after| {
                        push_body(&mut pushes, c, p, dv * -params.particle_mass, Some(after));
                    });
                }
                for axis in 0..S::DIM {
                    let outwards = (p[axis] <= params.bounds_min[axis] && v[axis] < 0.0)
                        || (p[axis] >= params.bounds_max[axis] && v[axis] > 0.0);
                    if outwards {
                        v[axis] = -v[axis] * params.collision_damping;
                    }
                }
                let finite = S::dot(p, p).is_finite() && S::dot(v, v).is_finite();
                (finite.then_some((p, v)), pushes)
            })
            .unzip();
        self.add_body_pushes(pushes);
        let mut rejected = 0;
        for (i, state) in new_states.into_iter().enumerate() {
            match state {
                Some((p, v)) => (self.positions[i], self.velocities[i]) = (p, v),
                None => {
                    self.velocities[i] = S::splat(0.0);
                    rejected += 1;
                }
            }
        }
        self.rejected += rejected;
        self.max_acceleration = 0.0;
    }

    /// Particle-steps rejected because their new state was not finite, since the start.
    pub fn rejected_count(&self) -> u64 {
        self.rejected
    }

    /// Largest acceleration of the last step, gravity included (length / time²).
    pub fn max_acceleration(&self) -> f64 {
        self.max_acceleration
    }

    /// Mean of the last step's densities (0 without particles).
    pub fn mean_density(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        self.densities.iter().sum::<f64>() / self.len() as f64
    }

    /// Mean of the last step's densities over the particles whose position
    /// lies in the box `[min, max]` (0 if none does). Used to measure the
    /// interior of a body of fluid, away from its under-dense free surface.
    pub fn mean_density_within(&self, min: S::Vector, max: S::Vector) -> f64 {
        let inside = |p: &S::Vector| (0..S::DIM).all(|a| p[a] >= min[a] && p[a] <= max[a]);
        let (sum, count) = self
            .positions
            .iter()
            .zip(&self.densities)
            .filter(|(p, _)| inside(p))
            .fold((0.0, 0usize), |(s, c), (_, &rho)| (s + rho, c + 1));
        if count == 0 {
            return 0.0;
        }
        sum / count as f64
    }

    /// Kinetic energy `0.5 m sum v²`.
    pub fn kinetic_energy(&self, particle_mass: f64) -> f64 {
        0.5 * particle_mass * self.velocities.iter().map(|&v| S::dot(v, v)).sum::<f64>()
    }

    /// Mean position (the origin without particles).
    pub fn centre_of_mass(&self) -> S::Vector {
        if self.is_empty() {
            return S::splat(0.0);
        }
        let sum = self.positions.iter().fold(S::splat(0.0), |acc, &p| acc + p);
        sum / self.len() as f64
    }

    /// Largest particle speed.
    pub fn max_speed(&self) -> f64 {
        self.velocities.iter().map(|&v| S::dot(v, v)).fold(0.0, f64::max).sqrt()
    }

    /// Largest x coordinate (how far a dam break has run; -inf without particles).
    pub fn front_position(&self) -> f64 {
        self.positions.iter().map(|p| p[0]).fold(f64::NEG_INFINITY, f64::max)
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
    pub(super) fn dam_break(tank: DVec2, column: DVec2, seed: u64) -> (FluidParams<Space2>, CpuSolver<Space2>) {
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

    /// A solver with the densities and neighbours of `positions` computed.
    fn prepared<S: Space>(params: &FluidParams<S>, positions: Vec<S::Vector>) -> CpuSolver<S> {
        let velocities = vec![S::splat(0.0); positions.len()];
        let mut solver = CpuSolver::new(SpawnData { positions, velocities });
        solver.predict(params, 0.0);
        solver.find_neighbours(params);
        solver.compute_densities(params);
        solver
    }

    fn pair_params<S: Space>() -> FluidParams<S> {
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
            wall_fill: 1.0,
        }
    }

    fn check_pair<S: Space>(a: S::Vector, b: S::Vector) {
        let params = pair_params::<S>();
        let solver = prepared(&params, vec![a, b]);
        let kernels = Kernels::<S>::new(params.smoothing_radius);
        let (f0, _) = solver.forces_on(&params, &kernels, 0);
        let (f1, _) = solver.forces_on(&params, &kernels, 1);
        assert_eq!(f0, -f1, "{}D pair {a:?} {b:?}", S::DIM);
        assert!(S::dot(f0, f0).is_finite() && S::dot(f0, f0) > 0.0);
        let offset = b - a;
        // Coincident pairs push along their hashed direction instead.
        if S::dot(offset, offset).sqrt() > COINCIDENT_FRACTION * params.smoothing_radius {
            assert!(S::dot(f0, offset) < 0.0, "positive pressure repels");
        }
    }

    #[test]
    fn pair_pressure_forces_are_equal_and_opposite() {
        check_pair::<Space2>(DVec2::new(0.1, 0.2), DVec2::new(0.5, -0.1));
        check_pair::<Space2>(DVec2::new(0.3, 0.3), DVec2::new(0.3, 0.3));
        check_pair::<Space2>(DVec2::new(0.3, 0.3), DVec2::new(0.3, 0.3 + 1e-9));
        check_pair::<Space3>(DVec3::new(0.1, 0.2, 0.3), DVec3::new(-0.4, 0.1, 0.5));
        check_pair::<Space3>(DVec3::splat(-2.0), DVec3::splat(-2.0));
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

    /// The adaptive bound's largest acceleration counts the interaction too: a lone particle
    /// (no pressure) without gravity feels exactly the pull.
    #[test]
    fn max_acceleration_includes_the_interaction() {
        let params = FluidParams {
            gravity: DVec2::ZERO,
            interaction_point: DVec2::new(100.0, 100.0),
            interaction_radius: 50.0,
            interaction_strength: 2.0e5,
            ..FluidParams::<Space2>::water()
        };
        let mut solver = CpuSolver::new(SpawnData {
            positions: vec![DVec2::new(75.0, 100.0)],
            velocities: vec![DVec2::ZERO],
        });
        solver.step(&params, params.time_step);
        assert!(
            (solver.max_acceleration() - 1.0e5).abs() < 1e-6,
            "{}",
            solver.max_acceleration()
        );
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

    #[test]
    fn speed_is_clamped_and_non_finite_steps_are_rejected() {
        let mut params = pair_params::<Space2>();
        params.max_speed = 5.0;
        let spawn = SpawnData {
            positions: vec![DVec2::ZERO],
            velocities: vec![DVec2::new(300.0, -400.0)],
        };
        let mut solver = CpuSolver::new(spawn);
        solver.integrate(&params, 0.01);
        assert!(
            (solver.velocities()[0].length() - 5.0).abs() < 1e-12,
            "clamped to max_speed"
        );
        assert_eq!(solver.rejected_count(), 0);

        solver.velocities[0] = DVec2::new(f64::NAN, 0.0);
        let before = solver.positions()[0];
        solver.integrate(&params, 0.01);
        assert_eq!(solver.positions()[0], before, "a non-finite step keeps the position");
        assert_eq!(solver.velocities()[0], DVec2::ZERO);
        assert_eq!(solver.rejected_count(), 1);
    }
}

#[cfg(test)]
mod dam_break_tests {
    use super::*;
    use crate::params::WATER_SPACING_2D;
    use crate::space::{Space2, Space3};
    use crate::spawn::{Amount, Region, SpawnSpec};
    use glam::{DVec2, DVec3};

    /// The mean density of the interior of the fluid in `tank`, relative to rho0, minus 1: 2h
    /// below the free surface (the 5th percentile of y) and 2h from the walls and the floor,
    /// where a particle has a full neighbourhood.
    fn interior_density_error(solver: &CpuSolver<Space2>, params: &FluidParams<Space2>, tank: DVec2) -> f64 {
        let h = params.smoothing_radius;
        let mut ys: Vec<f64> = solver.positions().iter().map(|p| p.y).collect();
        ys.sort_by(f64::total_cmp);
        let surface = ys[ys.len() / 20];
        let interior = solver.mean_density_within(
            DVec2::new(2.0 * h, surface + 2.0 * h),
            DVec2::new(tank.x - 2.0 * h, tank.y - 2.0 * h),
        );
        interior / params.target_density - 1.0
    }

    /// A 160 x 280 px column of water at the spacing the presets assume, against the left wall
    /// and on the floor of `tank` (y grows down).
    fn column_spec(tank: DVec2) -> SpawnSpec<Space2> {
        SpawnSpec {
            regions: vec![Region {
                min: DVec2::new(0.0, tank.y - 280.0),
                max: DVec2::new(160.0, tank.y),
            }],
            amount: Amount::Spacing(WATER_SPACING_2D),
            initial_velocity: DVec2::ZERO,
            jitter: 0.1 * WATER_SPACING_2D,
            seed: 11,
        }
    }

    /// Mean kinetic energy over `frames` frames.
    fn mean_energy(solver: &mut CpuSolver<Space2>, params: &FluidParams<Space2>, frames: usize) -> f64 {
        let mut sum = 0.0;
        for _ in 0..frames {
            solver.step_frame(params);
            sum += solver.kinetic_energy(params.particle_mass);
        }
        sum / frames as f64
    }

    /// The water preset in a 400 x 300 px tank: a 160 x 280 px column
    /// (1075 particles) collapses, sloshes and calms down within 3 s
    /// (3600 steps; a few hundred steps is only the first 0.3 s of the fall).
    #[test]
    fn dam_break_collapses_and_settles() {
        let tank = DVec2::new(400.0, 300.0);
        let params = FluidParams {
            bounds_max: tank,
            ..FluidParams::<Space2>::water()
        };
        let mut solver = CpuSolver::new(column_spec(tank).spawn());
        assert_eq!(solver.len(), 1075);
        let sound_speed = (params.pressure_multiplier * params.target_density).sqrt();
        let mut energies = Vec::new();
        for _ in 0..6 {
            energies.push(mean_energy(&mut solver, &params, 30));
            let inside = solver
                .positions()
                .iter()
                .all(|p| p.is_finite() && p.cmpge(params.bounds_min).all() && p.cmple(params.bounds_max).all());
            assert!(inside, "a particle left the tank or is not finite");
            assert!(
                solver.max_speed() < 0.5 * sound_speed,
                "blow-up: {}",
                solver.max_speed()
            );
        }
        // The collapse (the more energetic of the 0.5 s windows in the first
        // second) against 2.5..3 s; measured ratio 0.08..0.09 over 5 seeds.
        let (early, late) = (energies[0].max(energies[1]), energies[5]);
        assert!(late < 0.2 * early, "kinetic energy {energies:?}");
        assert!(solver.front_position() > 350.0, "the water reached the far wall");

        // Interior: 2h below the free surface (5th percentile of y) and 2h
        // from the walls and floor. Measured 1.7..1.8% under rho0 (5 seeds),
        // the near pressure's background pressure documented on the preset.
        let error = interior_density_error(&solver, &params, tank);
        assert!(error.abs() < 0.03, "interior density off by {error}");
    }

    /// The position-based solver at two steps per frame: a dam break stays stable (nothing
    /// rejected, no kinetic energy above the column's starting potential energy, speeds far
    /// below the clamp), reaches the far wall, calms down, and its interior settles near rho0.
    #[test]
    fn position_based_dam_break_is_stable_and_settles() {
        let tank = DVec2::new(400.0, 300.0);
        let params = FluidParams {
            bounds_max: tank,
            ..FluidParams::<Space2>::realtime()
        };
        let mut solver = CpuSolver::new(column_spec(tank).spawn());
        let m = params.particle_mass;
        let potential: f64 = solver
            .positions()
            .iter()
            .map(|p: &DVec2| m * params.gravity.y * (tank.y - p.y))
            .sum();
        let mut energies = Vec::new();
        let mut top_speed: f64 = 0.0;
        for _ in 0..12 {
            let mut sum = 0.0;
            for _ in 0..15 {
                solver.step_frame(&params);
                let ke = solver.kinetic_energy(m);
                assert!(
                    ke <= potential,
                    "kinetic energy {ke} above the starting potential {potential}"
                );
                top_speed = top_speed.max(solver.max_speed());
                sum += ke;
            }
            energies.push(sum / 15.0);
        }
        assert_eq!(solver.rejected_count(), 0);
        assert!(top_speed < 0.2 * params.max_speed, "top speed {top_speed}");
        let inside = solver
            .positions()
            .iter()
            .all(|p| p.is_finite() && p.cmpge(params.bounds_min).all() && p.cmple(params.bounds_max).all());
        assert!(inside, "a particle left the tank or is not finite");
        let early = energies[..4].iter().copied().fold(0.0, f64::max);
        let late = energies[11];
        assert!(late < 0.3 * early, "kinetic energy {energies:?}");
        let error = interior_density_error(&solver, &params, tank);
        assert!(error.abs() < 0.03, "interior density off by {error}");
        eprintln!("position-based dam break: energies {energies:?}, top speed {top_speed}, interior {error}");
    }

    /// A dam break past a circle and a turned slab, into a wall thinner than a spacing, with
    /// both solvers: the water reaches every obstacle and never crosses the wall, and no
    /// particle ever gets half a spacing inside one (the fluid's frame, y down).
    #[test]
    fn dam_break_stays_out_of_colliders() {
        use crate::collider::{Collider, Shape};
        let tank = DVec2::new(400.0, 200.0);
        let obstacles = vec![
            Collider::fixed(
                Shape::Ball { radius: 12.0 },
                DVec2::new(170.0, 170.0),
                [1.0, 0.0, 0.0, 0.0],
            ),
            Collider::fixed(
                Shape::Box {
                    half_extents: DVec2::new(25.0, 4.0),
                },
                DVec2::new(240.0, 175.0),
                [0.866, 0.5, 0.0, 0.0],
            ),
            Collider::fixed(
                Shape::Box {
                    half_extents: DVec2::new(1.0, 100.0),
                },
                DVec2::new(320.0, 100.0),
                [1.0, 0.0, 0.0, 0.0],
            ),
        ];
        for solver in [Solver::Forces, Solver::PositionBased] {
            let (mut params, mut sim) = super::tests::dam_break(tank, DVec2::new(150.0, 180.0), 3);
            params.solver = solver;
            if solver == Solver::PositionBased {
                (params.time_step, params.substeps) = (1.0 / 120.0, 2);
            }
            sim.set_colliders(obstacles.clone());
            let mut reached = [false; 3];
            let frames = 90;
            for _ in 0..frames {
                sim.step_frame(&params);
                for (k, c) in obstacles.iter().enumerate() {
                    let depths: Vec<f64> = sim.positions().iter().map(|&p| c.distance(p)).collect();
                    let deep = depths.iter().filter(|&&d| d < -0.5 * WATER_SPACING_2D).count();
                    assert_eq!(deep, 0, "{solver:?}: {deep} particles deep inside obstacle {k}");
                    reached[k] |= depths.iter().any(|&d| d < WATER_SPACING_2D);
                }
            }
            assert_eq!(reached, [true; 3], "{solver:?}: the water did not reach every obstacle");
            assert_eq!(sim.rejected_count(), 0);
            // Nothing gets past the thin wall.
            assert!(
                sim.positions().iter().all(|p| p.x < 321.0),
                "{solver:?} crossed the thin wall"
            );
        }
    }

    /// Twice the mean height of the particles above the floor (`axis` 1, the floor the side
    /// gravity points to): the height of a column of uniform density.
    fn column_height<S: Space>(solver: &CpuSolver<S>, params: &FluidParams<S>) -> f64 {
        let height = |p: &S::Vector| {
            if params.gravity[1] > 0.0 {
                params.bounds_max[1] - p[1]
            } else {
                p[1] - params.bounds_min[1]
            }
        };
        2.0 * solver.positions().iter().map(height).sum::<f64>() / solver.len() as f64
    }

    /// A column of the realtime preset spanning its tank, `depth` deep, settled for 2 s: its
    /// height over the spawn's (the tank's walls count as fluid at rest, so the fluid near
    /// them and near the floor is not squeezed to make up for the neighbours it lacks), and the
    /// share of its particles within 0.05 h of a wall (lined up on it).
    fn settled_fill<S: Space>(params: &FluidParams<S>, depth: f64) -> (f64, f64) {
        let mut min = params.bounds_min;
        let mut max = params.bounds_max;
        if params.gravity[1] > 0.0 {
            min[1] = max[1] - depth;
        } else {
            max[1] = min[1] + depth;
        }
        let spec = SpawnSpec {
            regions: vec![Region { min, max }],
            amount: Amount::Spacing(params.particle_spacing),
            initial_velocity: S::splat(0.0),
            jitter: 0.0,
            seed: 1,
        };
        let mut solver = CpuSolver::new(spec.spawn());
        let spawned = column_height(&solver, params);
        for _ in 0..120 {
            solver.step_frame(params);
        }
        assert_eq!(solver.rejected_count(), 0);
        let h = params.smoothing_radius;
        let on_walls = solver
            .positions()
            .iter()
            .filter(|p| {
                (0..S::DIM).any(|a| p[a] - params.bounds_min[a] < 0.05 * h || params.bounds_max[a] - p[a] < 0.05 * h)
            })
            .count();
        (
            column_height(&solver, params) / spawned,
            on_walls as f64 / solver.len() as f64,
        )
    }

    /// The realtime presets' columns, 15 (6) particles deep in 2D (3D), settle within 7% of
    /// their spawn's height: measured 0.969 and 0.959 with the tank's walls in the density
    /// constraint, 0.779 and 0.497 without them (`wall_fill` 0). Fewer particles line up on the
    /// walls: 0.5% in 2D, and in 3D 8.3-8.8% against 57% with `wall_fill` 0.
    #[test]
    fn settled_columns_keep_their_height() {
        let flat = FluidParams {
            bounds_max: DVec2::new(160.0, 300.0),
            ..FluidParams::<Space2>::realtime()
        };
        let (fill_2d, lined_2d) = settled_fill(&flat, 96.0);
        let box_3d = FluidParams {
            bounds_max: DVec3::new(0.3, 0.5, 0.3),
            ..FluidParams::<Space3>::realtime()
        };
        let (fill_3d, lined_3d) = settled_fill(&box_3d, 0.15);
        let empty_walls = FluidParams {
            wall_fill: 0.0,
            ..box_3d
        };
        let (fill_empty, lined_empty) = settled_fill(&empty_walls, 0.15);
        eprintln!(
            "settled fill: 2D {fill_2d:.3} ({lined_2d:.3} on the walls), 3D {fill_3d:.3} ({lined_3d:.3}), \
             3D with wall_fill 0 {fill_empty:.3} ({lined_empty:.3})"
        );
        assert!(fill_2d > 0.93 && fill_3d > 0.93, "2D {fill_2d}, 3D {fill_3d}");
        assert!(fill_empty < 0.6, "wall_fill 0: {fill_empty}");
        assert!(
            lined_2d < 0.02 && lined_3d < lined_empty / 3.0,
            "on the walls: 2D {lined_2d}, 3D {lined_3d} against {lined_empty}"
        );
    }

    /// The seed preset (tiny acceleration scale) stays finite and in bounds.
    #[test]
    fn seed_preset_is_stable() {
        let params = FluidParams::<Space2>::seed();
        let spec = SpawnSpec {
            regions: vec![Region {
                min: DVec2::new(0.0, 300.0),
                max: DVec2::new(200.0, 500.0),
            }],
            amount: Amount::Count(900),
            initial_velocity: DVec2::new(50.0, 0.0),
            jitter: 0.5,
            seed: 1,
        };
        let mut solver = CpuSolver::new(spec.spawn());
        for _ in 0..10 {
            solver.step_frame(&params);
        }
        assert!(solver.positions().iter().all(|p| p.is_finite()));
        assert!(solver.max_speed() < 100.0);
    }
}
