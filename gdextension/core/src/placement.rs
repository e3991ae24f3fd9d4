//! Where a new particle may go: not on top of the water already there, nor of another new one.
//! A particle put closer than [`MIN_SEPARATION`] spacings to another is dropped instead of
//! added, so a script that adds particles into a full tank cannot make the solver push apart
//! particles that sit on each other (the fluid would explode). On the GPU the new particles of
//! one call are checked against each other here and against the water in the append pass.

use crate::hash::SpatialHash;
use crate::space::Space;

/// The least distance, in particle spacings, between a new particle and any other: more than
/// the widest hole of the water's lattice (0.71 spacings in a square one, 0.87 in a cubic one),
/// so no particle is added inside water at rest, and less than one spacing, so a block added on
/// the lattice beside the water is kept whole. The position-based solver pushes apart pairs
/// closer than this ([`crate::solver::MIN_PAIR_DISTANCE_FRACTION`]).
pub const MIN_SEPARATION: f64 = 0.9;

/// Which of `candidates` to keep so that no two kept ones are closer than `distance`: each is
/// kept unless an earlier kept one is that close (the first of a close pair stays).
pub fn spread_out<S: Space>(candidates: &[S::Vector], distance: f64) -> Vec<bool> {
    if distance.is_nan() || distance <= 0.0 {
        return vec![true; candidates.len()];
    }
    let mut hash = SpatialHash::<S>::default();
    hash.build(candidates, distance);
    let mut kept = vec![false; candidates.len()];
    for i in 0..candidates.len() {
        let mut clear = true;
        hash.for_each_neighbour(candidates, i, |j, _, _| clear &= j >= i || !kept[j]);
        kept[i] = clear;
    }
    kept
}

/// Which of `candidates` are at least `distances[k]` (0: not checked) from every point of
/// `water`.
pub fn clear_of<S: Space>(water: &[S::Vector], candidates: &[S::Vector], distances: &[f64]) -> Vec<bool> {
    assert_eq!(candidates.len(), distances.len(), "one distance per candidate");
    let cell = distances.iter().copied().fold(0.0, f64::max);
    if water.is_empty() || cell <= 0.0 {
        return vec![true; candidates.len()];
    }
    let all: Vec<S::Vector> = water.iter().chain(candidates).copied().collect();
    let mut hash = SpatialHash::<S>::default();
    hash.build(&all, cell);
    (0..candidates.len())
        .map(|k| {
            let d2 = distances[k] * distances[k];
            let mut clear = true;
            hash.for_each_neighbour(&all, water.len() + k, |j, _, r2| {
                clear &= j >= water.len() || r2 >= d2;
            });
            clear
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{Space2, Space3};
    use glam::{DVec2, DVec3};

    #[test]
    fn close_pairs_keep_their_first() {
        let points = [
            DVec2::new(0.0, 0.0),
            DVec2::new(0.5, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.2, 0.3),
        ];
        assert_eq!(
            spread_out::<Space2>(&points, MIN_SEPARATION),
            [true, false, true, false]
        );
        assert_eq!(spread_out::<Space2>(&points, 0.0), [true; 4]);
    }

    #[test]
    fn no_candidate_fits_inside_a_lattice_of_water() {
        let water: Vec<DVec3> = (0..512)
            .map(|i| DVec3::new((i % 8) as f64, (i / 8 % 8) as f64, (i / 64) as f64))
            .collect();
        // The lattice's holes inside the water (a face's centre, a cube's centre, off centre),
        // a point on the lattice beside it, and one far off.
        let candidates = [
            DVec3::new(3.5, 3.5, 3.0),
            DVec3::new(3.5, 3.5, 3.5),
            DVec3::new(3.4, 3.6, 3.5),
            DVec3::new(8.0, 3.0, 3.0),
            DVec3::new(20.0, 0.0, 0.0),
        ];
        let kept = clear_of::<Space3>(&water, &candidates, &[MIN_SEPARATION; 5]);
        assert_eq!(kept, [false, false, false, true, true]);
        assert_eq!(clear_of::<Space3>(&water, &candidates, &[0.0; 5]), [true; 5]);
    }
}
