//! A simulation's saved state on the backends' side: the particles ([`ParticleState`]), the
//! latest frame's top speed and acceleration, from which the driver plans the next frame's
//! adaptive substeps, and the driver's clock. The driver has no time accumulator: each tick
//! simulates its whole frame time (adaptive) or its fixed substeps, so nothing else carries
//! over from one frame to the next.

use sph_core::{Lifetimes, ParticleState, Population, Space};

use super::FrameStats;

/// What a simulation continues from.
#[derive(Clone, Debug, PartialEq)]
pub struct SimState<S: Space> {
    /// The live particles and their population.
    pub particles: ParticleState<S>,
    /// The latest frame's statistics as the next frame's substeps are planned from (only the
    /// top speed and acceleration are kept).
    pub stats: FrameStats,
    /// Fluid seconds simulated since the start.
    pub simulated_time: f64,
    /// Substeps run since the start.
    pub steps: u64,
    /// The particles that leave at a set time.
    pub lifetimes: Lifetimes,
}

impl<S: Space> SimState<S> {
    /// Why the state cannot continue in a budget of `capacity` particles, if it cannot: the
    /// particles' arrays, the population's parts, the clock and the statistics.
    pub fn check(&self, capacity: usize) -> Result<(), String> {
        self.particles.check()?;
        let p = &self.particles;
        Population::restore(p.ids.clone(), p.next_id, capacity, p.counts)?;
        if !(self.simulated_time.is_finite() && self.simulated_time >= 0.0) {
            return Err(format!("simulated_time = {} is not a time >= 0", self.simulated_time));
        }
        for (name, value) in [
            ("max_speed", self.stats.max_speed),
            ("max_acceleration", self.stats.max_acceleration),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{name} = {value} is not a finite value >= 0"));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sph_core::{PopulationCounts, Space2};

    fn two() -> SimState<Space2> {
        SimState {
            particles: ParticleState {
                positions: vec![DVec2::new(1.0, 2.0), DVec2::new(3.0, 4.0)],
                velocities: vec![DVec2::ZERO; 2],
                ids: vec![0, 5],
                next_id: 6,
                counts: PopulationCounts {
                    spawned: 2,
                    added: 4,
                    dropped: 1,
                    removed: 3,
                },
                rejected: 0,
            },
            stats: FrameStats::default(),
            simulated_time: 1.5,
            steps: 90,
            lifetimes: Lifetimes::default(),
        }
    }

    #[test]
    fn a_state_that_cannot_continue_says_why() {
        assert_eq!(two().check(2), Ok(()));
        assert!(two().check(1).unwrap_err().contains("budget of 1"));
        let mut late = two();
        late.simulated_time = f64::NAN;
        assert!(late.check(2).unwrap_err().contains("simulated_time = NaN"));
        let mut fast = two();
        fast.stats.max_speed = -1.0;
        assert!(fast.check(2).unwrap_err().contains("max_speed = -1"));
        let mut odd = two();
        odd.particles.ids.pop();
        assert!(odd
            .check(2)
            .unwrap_err()
            .contains("2 positions, 2 velocities and 1 ids"));
    }
}
