//! Moves against the colliders: swept so that a particle cannot pass through a wall thinner
//! than its step, then pushed out of any shape it is still within.

use super::{Collider, ColliderScale};
use crate::space::Space;

/// Most sphere-tracing steps a particle's move takes against one collider; a move not finished
/// by then stops where it got to (it never ends past a wall).
pub const MAX_SWEEP_STEPS: u32 = 16;

impl<S: Space> Collider<S> {
    /// The fraction of the move from `a` by `delta` (length `len` > 0) made before the particle
    /// enters this shape's skin of `margin`: sphere tracing, at least `margin` a step, where a
    /// step that ends in the skin moving inwards stops the move and one moving along or out of
    /// it goes on.
    fn sweep(&self, a: S::Vector, delta: S::Vector, len: f64, margin: f64, step: f64) -> f64 {
        let mut t = 0.0;
        for _ in 0..MAX_SWEEP_STEPS {
            let p = a + delta * t;
            let d = self.distance(p) - margin;
            if d <= 0.0 && S::dot(self.normal(p, step), delta) < 0.0 {
                return t;
            }
            t += d.max(margin) / len;
            if t >= 1.0 {
                return 1.0;
            }
        }
        t
    }
}

/// The first contact of a move from `a` by `delta` with any of `colliders`: the fraction of
/// the move made and the collider, if one stops it.
fn first_contact<S: Space>(
    colliders: &[Collider<S>],
    scale: ColliderScale,
    a: S::Vector,
    delta: S::Vector,
) -> (f64, Option<&Collider<S>>) {
    let len = S::dot(delta, delta).sqrt();
    let mut first = (1.0, None);
    if len > 0.0 {
        for c in colliders.iter().filter(|c| c.near(a, a + delta, scale.margin)) {
            let t = c.sweep(a, delta, len, scale.margin, scale.normal_step);
            if t < first.0 {
                first = (t, Some(c));
            }
        }
    }
    first
}

/// `p` inside the box from `lo` to `hi`.
fn clamp_to<S: Space>(mut p: S::Vector, (lo, hi): (S::Vector, S::Vector)) -> S::Vector {
    for axis in 0..S::DIM {
        p[axis] = p[axis].clamp(lo[axis], hi[axis]);
    }
    p
}

/// Where a particle moving from `a` (outside every collider) towards `b` ends, within the tank
/// `bounds` (`(min, max)`): swept to where it first enters a shape's skin, from there sliding
/// by the rest of the move less its inward part (swept too, to its first contact, so that a
/// slide cannot pass a wall either), then pushed out of any shape it is still within (a body
/// that moved onto it). `removed(collider, at, displacement)` reports each displacement a
/// collider took from the move (the position-based solver gives the body `mass *
/// displacement / dt`; the force solver's velocity response accounts for the momentum); a
/// push-out counts only as far as the body's own approach in the step of `dt` seconds.
pub fn constrain_move<S: Space>(
    colliders: &[Collider<S>],
    scale: ColliderScale,
    bounds: (S::Vector, S::Vector),
    dt: f64,
    a: S::Vector,
    b: S::Vector,
    mut removed: impl FnMut(&Collider<S>, S::Vector, S::Vector),
) -> S::Vector {
    let delta = clamp_to::<S>(b, bounds) - a;
    let (t, hit) = first_contact(colliders, scale, a, delta);
    let mut p = a + delta * t;
    if let Some(c) = hit {
        let n = c.normal(p, scale.normal_step);
        let rest = delta * (1.0 - t);
        let slide = clamp_to::<S>(p + rest - n * S::dot(rest, n).min(0.0), bounds) - p;
        let (s, _) = first_contact(colliders, scale, p, slide);
        let end = p + slide * s;
        removed(c, end, a + delta - end);
        p = end;
    }
    for c in colliders {
        if !c.near(p, p, scale.margin) {
            continue;
        }
        let d = c.distance(p) - scale.margin;
        if d < 0.0 {
            let n = c.normal(p, scale.normal_step);
            let pushed = clamp_to::<S>(p - n * d, bounds);
            // The body gives the particle the momentum of its own approach, no more: a
            // particle caught against a wall or another body cannot keep pushing it away.
            let approach = (S::dot(c.velocity_at(p), n).max(0.0) * dt).min(-d);
            removed(c, pushed, n * -approach);
            p = pushed;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collider::{Shape, TURN_30};
    use crate::space::Space2;
    use glam::DVec2;

    /// A fast particle cannot cross a wall thinner than its step, however it approaches it.
    #[test]
    fn moves_never_cross_a_thin_wall() {
        let scale = ColliderScale::new(16.0);
        let walls = [
            Collider::<Space2>::fixed(
                Shape::Box {
                    half_extents: DVec2::new(0.5, 50.0),
                },
                DVec2::ZERO,
                TURN_30,
            ),
            Collider::fixed(
                Shape::Segments {
                    points: vec![DVec2::new(30.0, -50.0), DVec2::new(30.0, 50.0)],
                },
                DVec2::ZERO,
                [1.0, 0.0, 0.0, 0.0],
            ),
        ];
        for k in 0..200 {
            let angle = k as f64 * 0.031;
            let a = DVec2::new(-12.0, -20.0 + 0.2 * k as f64);
            let b = a + DVec2::new(angle.cos(), angle.sin() - 0.5) * 40.0;
            let bounds = (DVec2::splat(-1000.0), DVec2::splat(1000.0));
            let end = constrain_move(&walls, scale, bounds, 0.01, a, b, |_, _, _| {});
            // Still on the left of the turned slab and of the wire.
            let slab_axis = DVec2::new(TURN_30[0], TURN_30[1]);
            assert!(end.dot(slab_axis) < 0.0, "crossed the slab: {a} -> {b} ended at {end}");
            assert!(end.x < 30.0, "crossed the wire: {a} -> {b} ended at {end}");
            for w in &walls {
                assert!(w.distance(end) >= scale.margin - 1e-9);
            }
        }
    }
}
