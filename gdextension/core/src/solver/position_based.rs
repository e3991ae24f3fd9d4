//! The position-based step (Macklin & Müller 2013, Jacobi): a few iterations per step project
//! the predicted positions towards the rest density, the colliders and the tank's walls counted
//! as fluid at rest, and push apart pairs closer than the minimum distance.

use rayon::prelude::*;

use super::tank_boundary::{keep_inside, move_bounds, tank_walls, turn_back};
use super::{clamp_speed, pair_direction, push_body, CpuSolver, COINCIDENT_FRACTION, MIN_DENSITY};
use crate::collider::{constrain_move, respond, BodyPush, Collider, ColliderScale};
use crate::kernels::{Kernels, WALL_SAMPLES};
use crate::params::FluidParams;
use crate::space::Space;

/// Position-based solver: the longest move one constraint's projection gives its particles (the
/// norm over all of them), as a fraction of `h`; it caps each multiplier. Jacobi iterations
/// overshoot where many compressed neighbours push at once (a splash into a corner); without a
/// cap that overshoot becomes a velocity of tens of `h` per second. Capping the multipliers
/// keeps every pair's correction antisymmetric, so the corrections add no momentum.
pub const MAX_PROJECTION_FRACTION: f64 = 0.1;

/// Position-based solver: the longest move one iteration gives a particle, as a fraction of
/// `h`. A safety net only: it scales a particle's whole correction, which breaks the pairs'
/// symmetry, so it lies well above what [`MAX_PROJECTION_FRACTION`] lets the neighbours add up
/// to in a flow (the colliders near a particle are looked for this far beyond it).
pub const MAX_CORRECTION_FRACTION: f64 = 0.5;

/// Position-based solver: pairs closer than this fraction of `particle_spacing` are pushed apart
/// ([`PAIR_OVERLAP_SHARE`]). The density constraint cannot keep a free surface's particles
/// apart: their neighbourhoods lack the air's half, so they sit below the rest density and push
/// nothing until they crowd. Without this, the top layer of a still pool held 1.8 particles per
/// spacing of width and a box of half the water's density floated at 0.39 of its height, not
/// 0.5. Below the lattice spacing, so water at rest never feels it: at 1.0 the lattice became a
/// jelly whose standing wave ran a third faster than theory. It is the distance below which
/// [`crate::placement`] refuses new particles, so an added particle is never pushed at once.
pub const MIN_PAIR_DISTANCE_FRACTION: f64 = crate::placement::MIN_SEPARATION;

/// Position-based solver: the share of a pair's overlap under the minimum distance
/// ([`MIN_PAIR_DISTANCE_FRACTION`]) that each of its particles moves away per iteration; a
/// quarter, so that a particle in several such pairs (Jacobi) does not overshoot.
pub const PAIR_OVERLAP_SHARE: f64 = 0.25;

/// The distance below which the position-based solver pushes a pair apart.
pub fn min_pair_distance<S: Space>(params: &FluidParams<S>) -> f64 {
    MIN_PAIR_DISTANCE_FRACTION * params.particle_spacing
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

/// Whether a step's iterations may stop at `mean_error` (the mean compression of the iterate).
fn converged<S: Space>(params: &FluidParams<S>, mean_error: f64) -> bool {
    params.max_density_error > 0.0 && mean_error <= params.max_density_error
}

impl<S: Space> CpuSolver<S> {
    /// One position-based step (Macklin & Müller 2013, Jacobi): predict, find neighbours once,
    /// then up to `iterations` times compute each particle's density constraint multiplier and
    /// move every particle by its neighbours' multipliers (kept inside the bounds); the velocity
    /// is the distance moved over `dt`, then smoothed by viscosity (the seed's eq. 7 term). The
    /// density kernel and its gradient are the seed's spiky² (eq. 1). With a
    /// `max_density_error`, the iterations stop once the mean compression is within it (the
    /// GPU decides the same after each constraint pass).
    pub(super) fn step_position_based(&mut self, params: &FluidParams<S>, dt: f64) {
        self.predict(params, dt);
        self.find_neighbours(params);
        let kernels = Kernels::<S>::new(params.smoothing_radius);
        self.last_iterations = 0;
        for iteration in 0..params.iterations {
            let mean_error = self.compute_lambdas(params, &kernels, iteration == 0);
            if converged(params, mean_error) {
                // A step that corrected nothing still keeps its moves inside and out of the
                // colliders (the GPU's later converged passes repeat this, which changes nothing).
                if iteration == 0 {
                    self.correct_positions(params, &kernels, dt, false);
                }
                break;
            }
            self.correct_positions(params, &kernels, dt, true);
            self.last_iterations += 1;
        }
        self.finish_position_based(params, &kernels, dt);
    }

    /// Density and constraint multiplier `lambda_i = -C_i / (sum_k |grad_k C_i|^2 + eps)` at the
    /// current iterate, with `C_i = max(rho_i / rho0 - 1, 0)` (only compression is corrected, so
    /// the free surface does not clump), at most [`MAX_PROJECTION_FRACTION`] `h / |grad C_i|`.
    /// The first iteration walks the cells (as the GPU's, which builds the lists there), later
    /// ones the lists. Returns the mean of `C_i` (0 without particles).
    fn compute_lambdas(&mut self, params: &FluidParams<S>, kernels: &Kernels<S>, first: bool) -> f64 {
        let (neighbours, lists, positions) = (&self.neighbours, &self.lists, &self.predicted);
        let (colliders, wall, ball) = (&self.colliders, &self.wall_table, &self.ball_table);
        let ids = self.population.ids();
        let h = params.smoothing_radius;
        let coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
        let m = params.particle_mass;
        let rho0 = params.target_density.max(MIN_DENSITY);
        let scale = m / rho0;
        let eps = params.relaxation / (h * h);
        let max_projection = MAX_PROJECTION_FRACTION * h;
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
                        let dir = pair_direction::<S>(ids[i], ids[j], offset, d, d2, coincident2);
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
                let squares = sum_sq + S::dot(grad_i, grad_i);
                // A gradient of 0 moves nothing: no cap (the division gives infinity).
                (rho, (-c / (squares + eps)).max(-max_projection / squares.sqrt()))
            })
            .unzip_into_vecs(&mut self.densities, &mut self.lambdas);
        self.near_densities.iter_mut().for_each(|n| *n = 0.0);
        let errors: f64 = self.densities.par_iter().map(|&rho| (rho / rho0 - 1.0).max(0.0)).sum();
        errors / self.densities.len().max(1) as f64
    }

    /// Moves each particle by `-(m / rho0) sum_j (lambda_i + lambda_j) W'(d) dir_ij`, and away
    /// from each neighbour closer than [`min_pair_distance`] by [`PAIR_OVERLAP_SHARE`] of the
    /// overlap, at most [`MAX_CORRECTION_FRACTION`] `h` (a safety net), reading the old iterate (Jacobi), and
    /// keeps it inside the bounds and out of the colliders; without `project`, only the last.
    fn correct_positions(&mut self, params: &FluidParams<S>, kernels: &Kernels<S>, dt: f64, project: bool) {
        let (lists, positions, lambdas) = (&self.lists, &self.predicted, &self.lambdas);
        let (starts, colliders, wall) = (&self.positions, &self.colliders, &self.wall_table);
        let ids = self.population.ids();
        let ball = &self.ball_table;
        let scale = ColliderScale::new(params.smoothing_radius);
        let h = params.smoothing_radius;
        let coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
        let rest_volume = params.particle_mass / params.target_density.max(MIN_DENSITY);
        let max_correction = MAX_CORRECTION_FRACTION * h;
        let min_distance = min_pair_distance(params);
        let momentum = params.particle_mass / dt;
        let (corrected, pushes): (Vec<S::Vector>, Vec<Vec<BodyPush<S>>>) = (0..positions.len())
            .into_par_iter()
            .map(|i| {
                let mut dp = S::splat(0.0);
                let mut walls = Vec::new();
                if project {
                    lists.for_each::<S>(positions, i, h, |j, offset, d2| {
                        if j == i {
                            return;
                        }
                        let d = d2.sqrt();
                        let dir = pair_direction::<S>(ids[i], ids[j], offset, d, d2, coincident2);
                        dp -= dir * ((lambdas[i] + lambdas[j]) * rest_volume * kernels.spiky2_derivative(d));
                        if d < min_distance {
                            dp -= dir * (PAIR_OVERLAP_SHARE * (min_distance - d));
                        }
                    });
                    // The colliders' part of the constraint: lambda times its gradient, away from
                    // each wall; what a wall pushes the particle by, the particle pushes it back.
                    for (c, _, gradient) in colliders_within(colliders, (wall, ball), positions[i], h) {
                        let push = gradient * lambdas[i];
                        dp += push;
                        walls.push((c, push));
                    }
                    dp += tank_walls(params, wall, positions[i], h).1 * lambdas[i];
                }
                let len = S::dot(dp, dp).sqrt();
                let kept = if len > max_correction {
                    max_correction / len
                } else {
                    1.0
                };
                dp = dp * kept;
                let mut p = keep_inside(params, positions[i] + dp);
                let mut pushes = Vec::new();
                for (c, push) in walls {
                    push_body(&mut pushes, c, positions[i], push * (-kept * momentum), None);
                }
                if !colliders.is_empty() {
                    // Swept from the step's start, which every earlier step left outside.
                    let bounds = move_bounds(params);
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
                let p = positions[i];
                let mut pushes = Vec::new();
                if !colliders.is_empty() {
                    let (damping, friction) = (params.collision_damping, params.collision_friction);
                    v = respond(colliders, scale, p, v, damping, friction, |c, dv, after| {
                        push_body(&mut pushes, c, p, dv * -params.particle_mass, Some(after));
                    });
                }
                // After the colliders' response, which can pass on a fast body's speed; the walls
                // only slow.
                v = clamp_speed::<S>(v, params.max_speed);
                v = turn_back(params, p, v);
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
}
