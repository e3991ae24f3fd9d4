//! The f64 CPU reference step: the same algorithm the GPU runs, generic over
//! the [`Space`], multi-threaded and bit-for-bit independent of the thread
//! count (every per-particle sum is done by one task, in the neighbour order).

use rayon::prelude::*;

use crate::hash::{NeighbourSearch, Neighbours};
use crate::kernels::Kernels;
use crate::params::FluidParams;
use crate::space::Space;
use crate::spawn::SpawnData;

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
    neighbours: Neighbours<S>,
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
            neighbours: Neighbours::new(NeighbourSearch::Hash),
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

    /// Advances one substep of `dt` seconds.
    pub fn step(&mut self, params: &FluidParams<S>, dt: f64) {
        self.predict(params, dt);
        self.neighbours
            .build(&self.predicted, params.smoothing_radius);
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
    fn forces_on(
        &self,
        params: &FluidParams<S>,
        kernels: &Kernels<S>,
        i: usize,
    ) -> (S::Vector, S::Vector) {
        let h = params.smoothing_radius;
        let coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
        let pressure =
            |k: usize| params.pressure_multiplier * (self.densities[k] - params.target_density);
        let near_pressure = |k: usize| params.near_pressure_multiplier * self.near_densities[k];
        let (p_i, pn_i, v_i) = (pressure(i), near_pressure(i), self.velocities[i]);
        let mut force = S::splat(0.0);
        let mut viscosity = S::splat(0.0);
        self.neighbours
            .for_each(&self.predicted, i, |j, offset, d2| {
                if j == i {
                    return;
                }
                let d = d2.sqrt();
                let dir = if d2 < coincident2 {
                    S::coincident_direction(i as u32, j as u32)
                } else {
                    offset / d
                };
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
        (0..this.len())
            .into_par_iter()
            .map(|i| {
                let (force, viscosity) = this.forces_on(params, &kernels, i);
                let a = force / this.densities[i].max(MIN_DENSITY);
                this.velocities[i]
                    + a * (params.acceleration_scale * dt)
                    + viscosity * (params.viscosity_strength * dt)
            })
            .collect_into_vec(&mut next);
        self.next_velocities = std::mem::replace(&mut self.velocities, next);
    }

    /// Step f: move and keep inside the bounds.
    fn integrate(&mut self, params: &FluidParams<S>, dt: f64) {
        let damping = params.collision_damping;
        self.positions
            .par_iter_mut()
            .zip(self.velocities.par_iter_mut())
            .for_each(|(x, v)| {
                *x += *v * dt;
                for axis in 0..S::DIM {
                    if x[axis] < params.bounds_min[axis] {
                        x[axis] = params.bounds_min[axis];
                        v[axis] = v[axis].abs() * damping;
                    } else if x[axis] > params.bounds_max[axis] {
                        x[axis] = params.bounds_max[axis];
                        v[axis] = -v[axis].abs() * damping;
                    }
                }
            });
    }

    /// Mean of the last step's densities (0 without particles).
    pub fn mean_density(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        self.densities.iter().sum::<f64>() / self.len() as f64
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
        self.velocities
            .iter()
            .map(|&v| S::dot(v, v))
            .fold(0.0, f64::max)
            .sqrt()
    }

    /// Largest x coordinate (how far a dam break has run; -inf without particles).
    pub fn front_position(&self) -> f64 {
        self.positions
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max)
    }
}
