//! A nozzle that emits particles into a running simulation without overlaps: the particles
//! enter on a lattice of `particle_spacing` across the nozzle, in layers that move with the jet.
//! A new layer is placed only once the last one has moved a spacing away from the nozzle (where
//! it would have been had it been placed in the middle of a frame), so the jet has the spawn
//! lattice's spacing along its axis too. The rate decides how many of a layer's points are
//! filled (the ones nearest the axis first); a nozzle that the water ahead blocks, or a full
//! budget, makes the jet wait. Generic over the dimension.

use crate::Space;

/// A nozzle's place and size, in the simulation's frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Nozzle<S: Space> {
    /// Where the layers enter.
    pub centre: S::Vector,
    /// The jet's direction (unit length).
    pub direction: S::Vector,
    /// The layer's lattice points, as offsets from the centre across the jet, nearest the axis
    /// first.
    offsets: Vec<S::Vector>,
}

impl<S: Space> Nozzle<S> {
    /// A nozzle at `centre` emitting along `direction` (unit), `half_width` across (2D: half its
    /// width; 3D: its radius) along the unit axes `across` (one in 2D, two in 3D, perpendicular
    /// to `direction` and to each other), with lattice points `spacing` apart. A nozzle
    /// narrower than a spacing has one point, on its axis; one over 4096 spacings (3D: 256)
    /// across is cut to that.
    pub fn new(centre: S::Vector, direction: S::Vector, across: &[S::Vector], half_width: f64, spacing: f64) -> Self {
        assert_eq!(
            across.len(),
            S::DIM - 1,
            "one axis across the jet per dimension but its own"
        );
        // Capped, so that a nozzle far wider than the tank cannot ask for millions of points.
        let cap = if S::DIM == 2 { 4096 } else { 256 };
        let per_axis = ((2.0 * half_width / spacing + 1e-9).floor() as usize).min(cap - 1) + 1;
        let coordinate = |i: usize| (i as f64 - (per_axis - 1) as f64 * 0.5) * spacing;
        let mut points: Vec<(f64, S::Vector)> = Vec::new();
        let lattice = per_axis.pow(across.len() as u32);
        for index in 0..lattice {
            let mut offset = S::splat(0.0);
            let mut rest = index;
            let mut squared = 0.0;
            for &axis in across {
                let c = coordinate(rest % per_axis);
                rest /= per_axis;
                offset += axis * c;
                squared += c * c;
            }
            if squared <= half_width * half_width * (1.0 + 1e-9) {
                points.push((squared, offset));
            }
        }
        if points.is_empty() {
            points.push((0.0, S::splat(0.0)));
        }
        // Stable: ties keep the lattice's order, so a layer's points are the same every time.
        points.sort_by(|a, b| a.0.total_cmp(&b.0));
        Nozzle {
            centre,
            direction,
            offsets: points.into_iter().map(|(_, o)| o).collect(),
        }
    }

    /// Points in a full layer.
    pub fn layer_len(&self) -> usize {
        self.offsets.len()
    }

    /// The most particles per second the nozzle passes at `speed` with layers `spacing` apart.
    pub fn max_rate(&self, speed: f64, spacing: f64) -> f64 {
        self.layer_len() as f64 * speed / spacing
    }
}

/// Why a jet placed fewer particles than its rate asked for in a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Hold {
    /// Nothing held it.
    #[default]
    None,
    /// The water ahead of the nozzle does not move away.
    Blocked,
    /// The budget had no room for the next layer.
    Full,
}

/// What the jet may do this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flow {
    /// Particles per second (0 or more).
    pub rate: f64,
    /// The jet's speed (units per second, 0 or more).
    pub speed: f64,
    /// The lattice spacing, also between layers.
    pub spacing: f64,
    /// Whether the water ahead of the nozzle lets a new layer in.
    pub open: bool,
    /// Free slots in the budget for this frame's layers.
    pub room: usize,
}

/// The particles a jet placed in a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Emitted<S: Space> {
    /// Their positions.
    pub positions: Vec<S::Vector>,
    /// Their velocities.
    pub velocities: Vec<S::Vector>,
    /// What held the jet back, if anything did.
    pub hold: Hold,
}

/// A jet's state between frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// How far the last layer has moved from the nozzle, as a share of a spacing (1: a new layer
    /// may enter now).
    travelled: f64,
    /// Particles the rate has asked for and no layer has taken yet.
    credit: f64,
    /// Particles asked for by bursts, not yet placed.
    burst: u64,
}

impl Default for Jet {
    fn default() -> Self {
        Jet {
            travelled: 1.0,
            credit: 0.0,
            burst: 0,
        }
    }
}

impl Jet {
    /// Asks for `count` more particles, placed in the coming layers besides the rate's.
    pub fn burst(&mut self, count: u64) {
        self.burst += count;
    }

    /// Burst particles still to come.
    pub fn pending_burst(&self) -> u64 {
        self.burst
    }

    /// Advances the jet by `dt` seconds: the rate's particles join the credit (at most a
    /// layer's worth is kept across frames, so a jet that waited does not gush; none at a rate
    /// of 0), the last layer
    /// moves on at the jet's speed, and each layer that is due is placed where it would be now,
    /// inside `inside`. A layer takes the burst's particles first, then the rate's.
    pub fn advance<S: Space>(
        &mut self,
        nozzle: &Nozzle<S>,
        flow: Flow,
        dt: f64,
        inside: impl Fn(S::Vector) -> bool,
    ) -> Emitted<S> {
        let mut out = Emitted {
            positions: Vec::new(),
            velocities: Vec::new(),
            hold: Hold::None,
        };
        let full = nozzle.layer_len();
        // A jet turned off keeps none of its rate's particles for later.
        if flow.rate <= 0.0 {
            self.credit = 0.0;
        }
        self.credit += flow.rate * dt;
        let moving = flow.speed > 0.0 && flow.spacing > 0.0;
        if moving {
            self.travelled += flow.speed * dt / flow.spacing;
        }
        let mut room = flow.room;
        while moving && self.travelled >= 1.0 {
            let wanted = (self.burst.min(full as u64) as usize + self.credit.floor().max(0.0) as usize).min(full);
            if wanted == 0 {
                break;
            }
            if !flow.open {
                out.hold = Hold::Blocked;
                break;
            }
            if wanted > room {
                out.hold = Hold::Full;
                break;
            }
            self.travelled -= 1.0;
            let along = nozzle.direction * (self.travelled * flow.spacing);
            let velocity = nozzle.direction * flow.speed;
            let mut placed = 0;
            for &offset in &nozzle.offsets[..wanted] {
                let p = nozzle.centre + along + offset;
                if inside(p) {
                    out.positions.push(p);
                    out.velocities.push(velocity);
                    placed += 1;
                }
            }
            room -= placed;
            let from_burst = self.burst.min(wanted as u64);
            self.burst -= from_burst;
            self.credit -= (wanted as u64 - from_burst) as f64;
        }
        // A layer that is due but was not placed enters at the nozzle as soon as it may.
        self.travelled = self.travelled.min(1.0);
        self.credit = self.credit.min(full as f64);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Space2, Space3};
    use glam::{DVec2, DVec3};

    fn hose(half_width: f64) -> Nozzle<Space2> {
        Nozzle::new(DVec2::ZERO, DVec2::X, &[DVec2::Y], half_width, 1.0)
    }

    fn flow(rate: f64, speed: f64) -> Flow {
        Flow {
            rate,
            speed,
            spacing: 1.0,
            open: true,
            room: usize::MAX,
        }
    }

    #[test]
    fn layers_are_a_lattice_across_and_along_the_jet() {
        let nozzle = hose(1.0);
        assert_eq!(nozzle.layer_len(), 3);
        let mut jet = Jet::default();
        let mut all: Vec<DVec2> = Vec::new();
        // 10 frames of 0.3 s at 1 unit/s, the particles moving with the jet: a layer every
        // spacing of travel, 3 per layer.
        for _ in 0..10 {
            for p in &mut all {
                p.x += 0.3;
            }
            all.extend(jet.advance(&nozzle, flow(12.0, 1.0), 0.3, |_| true).positions);
        }
        assert_eq!(all.len(), 12, "layers at 0, 1, 2 and 3 s of travel (3 s is 2.7 s in)");
        for (i, a) in all.iter().enumerate() {
            for b in &all[i + 1..] {
                assert!(a.distance(*b) >= 1.0 - 1e-9, "{a} and {b} closer than a spacing");
            }
        }
    }

    #[test]
    fn the_rate_is_kept_below_the_nozzles_capacity() {
        let nozzle = hose(2.0);
        let mut jet = Jet::default();
        let (rate, frames, dt) = (7.3, 600, 1.0 / 60.0);
        let mut count = 0;
        for _ in 0..frames {
            count += jet.advance(&nozzle, flow(rate, 5.0), dt, |_| true).positions.len();
        }
        let expected = rate * frames as f64 * dt;
        assert!(
            (count as f64 - expected).abs() <= nozzle.layer_len() as f64,
            "{count} vs {expected}"
        );
    }

    #[test]
    fn a_blocked_or_full_jet_waits_and_does_not_gush() {
        let nozzle = hose(1.0);
        let mut jet = Jet::default();
        let blocked = Flow {
            open: false,
            ..flow(30.0, 2.0)
        };
        for _ in 0..60 {
            assert!(jet.advance(&nozzle, blocked, 1.0 / 60.0, |_| true).positions.is_empty());
        }
        assert_eq!(jet.advance(&nozzle, blocked, 1.0 / 60.0, |_| true).hold, Hold::Blocked);
        let full = Flow {
            room: 2,
            ..flow(30.0, 2.0)
        };
        assert_eq!(jet.advance(&nozzle, full, 1.0 / 60.0, |_| true).hold, Hold::Full);
        let e = jet.advance(&nozzle, flow(30.0, 2.0), 1.0 / 60.0, |_| true);
        assert_eq!(e.positions.len(), 3, "one layer, not a second's worth");
        // Blocked again until a layer's credit is kept, then turned off: nothing more enters.
        for _ in 0..10 {
            jet.advance(&nozzle, blocked, 1.0 / 60.0, |_| true);
        }
        for _ in 0..60 {
            let off = jet.advance(&nozzle, flow(0.0, 2.0), 1.0 / 60.0, |_| true);
            assert!(off.positions.is_empty(), "a jet turned off keeps no credit");
        }
    }

    #[test]
    fn a_burst_enters_in_layers() {
        let nozzle = hose(1.0);
        let mut jet = Jet::default();
        jet.burst(7);
        let mut count = 0;
        for _ in 0..30 {
            count += jet.advance(&nozzle, flow(0.0, 6.0), 0.1, |_| true).positions.len();
        }
        assert_eq!((count, jet.pending_burst()), (7, 0));
    }

    #[test]
    fn a_round_nozzle_fills_its_disc_nearest_the_axis_first() {
        let nozzle = Nozzle::<Space3>::new(DVec3::ZERO, -DVec3::Z, &[DVec3::X, DVec3::Y], 1.0, 1.0);
        // 3 x 3 lattice points, the corners outside the radius.
        assert_eq!(nozzle.layer_len(), 5);
        assert_eq!(nozzle.offsets[0], DVec3::ZERO);
        let thin = Nozzle::<Space3>::new(DVec3::ZERO, -DVec3::Z, &[DVec3::X, DVec3::Y], 0.0, 1.0);
        assert_eq!(thin.layer_len(), 1);
    }
}
