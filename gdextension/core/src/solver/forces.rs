//! The force-based step (the seed's eqs. 1-8): density and near density, then pressure, near
//! pressure and viscosity change the velocities, and the particles move (explicit in time).

use rayon::prelude::*;

use super::tank_boundary::{bounce_off_walls, move_bounds};
use super::{
    clamp_speed, interaction_acceleration, pair_direction, push_body, CpuSolver, COINCIDENT_FRACTION, MIN_DENSITY,
};
use crate::collider::{constrain_move, respond, BodyPush, ColliderScale};
use crate::kernels::Kernels;
use crate::params::FluidParams;
use crate::space::Space;

impl<S: Space> CpuSolver<S> {
    /// One force-based substep (the seed's eqs. 1-8).
    pub(super) fn step_forces(&mut self, params: &FluidParams<S>, dt: f64) {
        self.last_iterations = 0;
        self.predict(params, dt);
        self.find_neighbours(params);
        self.compute_densities(params);
        self.apply_forces(params, dt);
        self.integrate(params, dt);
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
        let ids = self.population.ids();
        let mut force = S::splat(0.0);
        let mut viscosity = S::splat(0.0);
        self.lists.for_each::<S>(&self.predicted, i, h, |j, offset, d2| {
            if j == i {
                return;
            }
            let d = d2.sqrt();
            let dir = pair_direction::<S>(ids[i], ids[j], offset, d, d2, coincident2);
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
        let bounds = move_bounds(params);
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
                    // Clamped again after the response, which can pass on a fast body's speed.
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
                    nv = clamp_speed::<S>(nv, params.max_speed);
                }
                (nx, nv) = bounce_off_walls(params, nx, nv);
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::tests::pair_params;
    use crate::space::{Space2, Space3};
    use crate::spawn::SpawnData;
    use glam::{DVec2, DVec3};

    /// A solver with the densities and neighbours of `positions` computed.
    fn prepared<S: Space>(params: &FluidParams<S>, positions: Vec<S::Vector>) -> CpuSolver<S> {
        let velocities = vec![S::splat(0.0); positions.len()];
        let mut solver = CpuSolver::new(SpawnData { positions, velocities });
        solver.predict(params, 0.0);
        solver.find_neighbours(params);
        solver.compute_densities(params);
        solver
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
