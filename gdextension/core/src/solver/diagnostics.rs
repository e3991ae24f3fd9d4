//! Measures of the solver's state, for the tests, the tuning examples and the adaptive time
//! step: rejected steps, list overflows, the largest acceleration, densities, energy, extent.

use super::CpuSolver;
use crate::space::Space;

impl<S: Space> CpuSolver<S> {
    /// Particles of the last step with more neighbours within `h` than their list holds
    /// ([`Space::MAX_NEIGHBOURS`]; the later passes of that step left the extra ones out).
    pub fn list_overflows(&self) -> u32 {
        self.list_overflows
    }

    /// Particle-steps rejected because their new state was not finite, since the start.
    pub fn rejected_count(&self) -> u64 {
        self.rejected
    }

    /// Position-based solver: the constraint iterations (corrections) the last step ran: its
    /// `iterations`, or fewer where `max_density_error` stopped it early (0 for the force solver).
    pub fn last_iterations(&self) -> u32 {
        self.last_iterations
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
