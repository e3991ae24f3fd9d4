//! A simulation's particles as a saved state holds them, and the CPU solver's side of saving and
//! restoring: what it carries from one step to the next. Each step starts again from the
//! positions and velocities (the predicted positions, densities, multipliers and neighbour lists
//! are rewritten before they are read), so those, with the population, are the whole state; a
//! solver restored from it steps bit for bit as the one it was taken from.

use super::CpuSolver;
use crate::population::{Population, PopulationCounts};
use crate::space::Space;

/// The live particles in id order, with what the population needs to go on.
#[derive(Clone, Debug, PartialEq)]
pub struct ParticleState<S: Space> {
    /// Positions, one per live particle, in id order.
    pub positions: Vec<S::Vector>,
    /// Velocities, as many, in the same order.
    pub velocities: Vec<S::Vector>,
    /// The live particles' ids, ascending.
    pub ids: Vec<u32>,
    /// The id the next particle gets.
    pub next_id: u32,
    /// What came and went since the start.
    pub counts: PopulationCounts,
    /// Particle-steps rejected since the start.
    pub rejected: u64,
}

impl<S: Space> ParticleState<S> {
    /// Why the state cannot be a simulation's (arrays of different lengths, a value that is not
    /// finite), if it cannot; the population's parts are checked by [`Population::restore`].
    pub fn check(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.velocities.len() != n || self.ids.len() != n {
            return Err(format!(
                "{n} positions, {} velocities and {} ids: one of each per particle",
                self.velocities.len(),
                self.ids.len()
            ));
        }
        let finite = |v: &S::Vector| (0..S::DIM).all(|a| v[a].is_finite());
        if let Some(i) = self.positions.iter().position(|p| !finite(p)) {
            return Err(format!("positions[{i}] = {:?} is not finite", self.positions[i]));
        }
        if let Some(i) = self.velocities.iter().position(|v| !finite(v)) {
            return Err(format!("velocities[{i}] = {:?} is not finite", self.velocities[i]));
        }
        Ok(())
    }
}

impl<S: Space> CpuSolver<S> {
    /// The particles now.
    pub fn state(&self) -> ParticleState<S> {
        ParticleState {
            positions: self.positions.clone(),
            velocities: self.velocities.clone(),
            ids: self.population.ids().to_vec(),
            next_id: self.population.next_id(),
            counts: self.population.counts(),
            rejected: self.rejected,
        }
    }

    /// Continues from `state` in this solver's budget (its colliders and neighbour search
    /// stay), or refuses it, naming what is wrong, and changes nothing.
    pub fn restore(&mut self, state: &ParticleState<S>) -> Result<(), String> {
        state.check()?;
        let capacity = self.population.capacity();
        self.population = Population::restore(state.ids.clone(), state.next_id, capacity, state.counts)?;
        let n = state.positions.len();
        self.positions.clone_from(&state.positions);
        self.velocities.clone_from(&state.velocities);
        self.predicted.clone_from(&state.positions);
        for array in [&mut self.densities, &mut self.near_densities, &mut self.lambdas] {
            *array = vec![0.0; n];
        }
        self.rejected = state.rejected;
        self.max_acceleration = 0.0;
        self.last_iterations = 0;
        self.list_overflows = 0;
        self.body_pushes.clear();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::FluidParams;
    use crate::space::{Space2, Space3};
    use crate::spawn::{Amount, Region, SpawnSpec};
    use glam::{DVec2, DVec3};

    /// The solver's state as bits (positions, velocities, ids).
    fn bits<S: Space>(solver: &CpuSolver<S>) -> Vec<u64> {
        let s = solver.state();
        let vectors = s.positions.iter().chain(&s.velocities);
        vectors
            .flat_map(|v| (0..S::DIM).map(move |a| v[a].to_bits()))
            .chain(s.ids.iter().map(|&id| id as u64))
            .collect()
    }

    /// Runs `before` steps (removing and adding particles on the way), takes the state, and
    /// checks that a solver restored from it in another budget, over other particles, steps bit
    /// for bit as the original for `after` more steps, and adds particles with the same ids.
    fn check_continues<S: Space + PartialEq>(
        params: &FluidParams<S>,
        spawn: SpawnSpec<S>,
        before: usize,
        after: usize,
    ) {
        let mut original = CpuSolver::with_capacity(spawn.spawn(), 2000);
        for k in 0..before {
            original.step(params, params.time_step);
            if k == 1 {
                let (lo, hi) = (params.bounds_min, params.bounds_max);
                let centre = (lo + hi) * 0.5;
                original.remove_where(|x| (0..S::DIM).all(|a| (x[a] - centre[a]).abs() < 0.1 * (hi[a] - lo[a])));
                original.add_particles(&[centre], &[S::splat(0.0)]);
            }
        }
        assert!(
            original.population().counts().removed > 0,
            "{}D: particles left",
            S::DIM
        );
        let state = original.state();
        let mut restored = CpuSolver::with_capacity(SpawnSpec { seed: 99, ..spawn }.spawn(), 2000);
        restored.restore(&state).unwrap();
        assert_eq!(restored.state(), state);
        for _ in 0..after {
            original.step(params, params.time_step);
            restored.step(params, params.time_step);
        }
        assert!(
            bits(&original) == bits(&restored),
            "{}D: the restored run parts",
            S::DIM
        );
        let one = [(params.bounds_min + params.bounds_max) * 0.5];
        original.add_particles(&one, &[S::splat(0.0)]);
        restored.add_particles(&one, &[S::splat(0.0)]);
        assert_eq!(original.population(), restored.population(), "{}D", S::DIM);
    }

    #[test]
    fn a_restored_solver_steps_bit_for_bit_as_the_original() {
        let tank = DVec2::new(200.0, 150.0);
        let region = Region {
            min: DVec2::new(0.0, 50.0),
            max: DVec2::new(90.0, 150.0),
        };
        let spawn = SpawnSpec {
            regions: vec![region],
            amount: Amount::Spacing(6.4),
            initial_velocity: DVec2::ZERO,
            jitter: 0.6,
            seed: 3,
        };
        for preset in [FluidParams::<Space2>::water(), FluidParams::<Space2>::realtime()] {
            let params = FluidParams {
                bounds_max: tank,
                ..preset
            };
            check_continues(&params, spawn.clone(), 8, 12);
        }
        let params3 = FluidParams::<Space3> {
            bounds_max: DVec3::new(0.5, 0.4, 0.3),
            ..FluidParams::<Space3>::realtime()
        };
        let spawn3 = SpawnSpec {
            regions: vec![Region {
                min: DVec3::ZERO,
                max: DVec3::new(0.25, 0.3, 0.3),
            }],
            amount: Amount::Spacing(params3.particle_spacing),
            initial_velocity: DVec3::ZERO,
            jitter: 0.1 * params3.particle_spacing,
            seed: 4,
        };
        check_continues(&params3, spawn3, 6, 8);
    }

    #[test]
    fn a_malformed_state_is_refused_and_changes_nothing() {
        let spawn = SpawnSpec {
            regions: vec![Region {
                min: DVec2::ZERO,
                max: DVec2::new(40.0, 40.0),
            }],
            amount: Amount::Spacing(6.4),
            initial_velocity: DVec2::ZERO,
            jitter: 0.0,
            seed: 1,
        };
        let mut solver = CpuSolver::<Space2>::with_capacity(spawn.spawn(), 40);
        let good = solver.state();
        let before = solver.state();
        let mut short = good.clone();
        short.velocities.pop();
        let mut nan = good.clone();
        nan.positions[3].y = f64::NAN;
        let mut infinite = good.clone();
        infinite.velocities[0].x = f64::INFINITY;
        let mut big = good.clone();
        for _ in 0..20 {
            big.positions.push(DVec2::ZERO);
            big.velocities.push(DVec2::ZERO);
            big.ids.push(big.next_id);
            big.next_id += 1;
            big.counts.added += 1;
        }
        for (state, expected) in [
            (short, "velocities"),
            (nan, "positions[3]"),
            (infinite, "velocities[0]"),
            (big, "budget of 40"),
        ] {
            let why = solver.restore(&state).unwrap_err();
            assert!(why.contains(expected), "{why}");
            assert_eq!(solver.state(), before, "{expected}: nothing changed");
        }
    }
}
