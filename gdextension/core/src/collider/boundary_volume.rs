//! A collider's part in the position-based density constraint: the share of a particle's
//! neighbourhood it takes, counted as fluid at rest filling it.

use super::shapes::rotate;
use super::{Collider, Shape, GRID_SHARE_STEP_FRACTION, NORMAL_STEP_FRACTION};
use crate::kernels::{ball_fraction, wall_fraction, WALL_SAMPLES};
use crate::space::Space;

impl<S: Space> Collider<S> {
    /// What this collider adds to the density constraint of a particle at `p`, as fluid at
    /// rest filling it would: the share of a full neighbourhood it takes (`wall` and `ball` are
    /// [`crate::kernels::wall_fraction_table`] and [`crate::kernels::ball_fraction_table`]),
    /// and that share's gradient in `p`; `None` beyond `h`. A ball takes its own table. A box
    /// takes the product over its axes of the kernel's share between its two faces, exact for
    /// a separable kernel and within 2% of spiky²'s at a corner, where the plane through the
    /// nearest point counts two to three times too much (and a floating box floats too high);
    /// a distance grid takes that plane and its share correction
    /// ([`super::DistanceGrid::with_shares`]); other shapes take the plane. A particle inside
    /// counts as on the surface.
    pub fn wall_term(
        &self,
        wall: &[f64; WALL_SAMPLES],
        ball: &[f64],
        p: S::Vector,
        h: f64,
    ) -> Option<(f64, S::Vector)> {
        let mut q = rotate::<S>(&self.rotation, p - self.centre, true);
        let distance = self.shape.distance(q);
        if distance >= h {
            return None;
        }
        let normal = || self.normal(p, NORMAL_STEP_FRACTION * h);
        let e = match &self.shape {
            Shape::Box { half_extents } => *half_extents,
            Shape::Ball { radius } => {
                let (share, slope) = ball_fraction(ball, distance.max(0.0), *radius, h);
                return Some((share, normal() * slope));
            }
            Shape::Grid { grid } => {
                // The gradient by central differences of the whole share: the plane's kinks
                // where two surfaces are equally near, which its correction evens out only at
                // the grid's points.
                let share =
                    |x: S::Vector| wall_fraction(wall, grid.distance(x).max(0.0), h).0 + grid.share_correction(x);
                let step = GRID_SHARE_STEP_FRACTION * h;
                let mut slopes = S::splat(0.0);
                for axis in 0..S::DIM {
                    let mut e = S::splat(0.0);
                    e[axis] = step;
                    slopes[axis] = (share(q + e) - share(q - e)) / (2.0 * step);
                }
                let at = wall_fraction(wall, distance.max(0.0), h).0 + grid.share_correction(q);
                return Some((at.clamp(0.0, 1.0), rotate::<S>(&self.rotation, slopes, false)));
            }
            _ => {
                let (share, slope) = wall_fraction(wall, distance.max(0.0), h);
                return Some((share, normal() * slope));
            }
        };
        if distance < 0.0 {
            let nearest = (0..S::DIM)
                .max_by(|&a, &b| (q[a].abs() - e[a]).total_cmp(&(q[b].abs() - e[b])))
                .unwrap_or(0);
            q[nearest] = e[nearest].copysign(q[nearest]);
        }
        // The kernel's share beyond a plane at signed distance a, and its derivative in a.
        let beyond = |a: f64| {
            if a.abs() >= h {
                (if a > 0.0 { 0.0 } else { 1.0 }, 0.0)
            } else {
                let (share, slope) = wall_fraction(wall, a.abs(), h);
                (if a >= 0.0 { share } else { 1.0 - share }, slope)
            }
        };
        let (mut shares, mut slopes) = (S::splat(0.0), S::splat(0.0));
        for axis in 0..S::DIM {
            let (low, high) = (beyond(-e[axis] - q[axis]), beyond(e[axis] - q[axis]));
            shares[axis] = low.0 - high.0;
            slopes[axis] = high.1 - low.1;
        }
        let mut gradient = slopes;
        for axis in 0..S::DIM {
            for other in (0..S::DIM).filter(|&other| other != axis) {
                gradient[axis] *= shares[other];
            }
        }
        let share = (0..S::DIM).map(|axis| shares[axis]).product();
        Some((share, rotate::<S>(&self.rotation, gradient, false)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collider::distance_grid::tests::cube;
    use crate::collider::LevelGeometry;
    use crate::collider::TURN_30;
    use crate::space::{Space2, Space3};
    use glam::{DVec2, DVec3};
    use std::sync::Arc;

    /// The kernel's share inside `c` for a particle at `p`, summed over a fine lattice (the
    /// kernel integrates to 1).
    fn share_by_sum<S: Space>(c: &Collider<S>, p: S::Vector, h: f64) -> f64 {
        let kernels = crate::kernels::Kernels::<S>::new(h);
        let n: usize = if S::DIM == 2 { 400 } else { 100 };
        let cell = 2.0 * h / n as f64;
        let mut sum = 0.0;
        for index in 0..n.pow(S::DIM as u32) {
            let mut offset = S::splat(0.0);
            let mut rest = index;
            for axis in 0..S::DIM {
                offset[axis] = -h + ((rest % n) as f64 + 0.5) * cell;
                rest /= n;
            }
            if c.distance(p + offset) < 0.0 {
                sum += kernels.spiky2(S::dot(offset, offset).sqrt());
            }
        }
        sum * cell.powi(S::DIM as i32)
    }

    /// A level grid's share of a neighbourhood, and its gradient, over a flat face, in a
    /// concave corner and at convex ones, against the kernel summed over the grid's own solid
    /// (2D and 3D), with the lengths a fluid bakes with (cells of half a spacing). The plane
    /// through the nearest point alone misses the concave corner's second wall (0.21 against
    /// 0.32 beside it) and counts the convex corner's missing part (0.17 against 0.07).
    #[test]
    fn level_grids_take_their_share_at_corners() {
        fn check<S: Space>(
            level: LevelGeometry<S>,
            region: (S::Vector, S::Vector),
            spacing: f64,
            points: &[S::Vector],
        ) {
            let unturned = if S::DIM == 2 {
                [1.0, 0.0, 0.0, 0.0]
            } else {
                [0.0, 0.0, 0.0, 1.0]
            };
            let (wall, ball) = (
                crate::kernels::wall_fraction_table::<S>(),
                crate::kernels::ball_fraction_table::<S>(),
            );
            let (h, cell) = (1.0, 0.5 * spacing);
            let grid = level.bake(region, cell, h + 2.0 * cell, 0.5 * spacing).expect("bakes");
            let whole = grid.size.map(|n| 0..n as usize);
            let grid = Arc::new(grid.with_shares(h, &whole));
            let c = Collider::<S>::fixed(Shape::Grid { grid }, S::splat(0.0), unturned);
            for &p in points {
                let (share, gradient) = c.wall_term(&wall, &ball, p, h).expect("within h");
                let sum = share_by_sum(&c, p, h);
                assert!((share - sum).abs() < 0.035, "at {p:?}: {share} against {sum}");
                for axis in 0..S::DIM {
                    let mut e = S::splat(0.0);
                    e[axis] = 0.05;
                    let slope = (share_by_sum(&c, p + e, h) - share_by_sum(&c, p - e, h)) / 0.1;
                    assert!(
                        (gradient[axis] - slope).abs() < 0.04 + 0.25 * slope.abs(),
                        "at {p:?}, axis {axis}: {gradient:?} against {slope}"
                    );
                }
            }
        }
        // A floor from x -3 to 3 (y 0 to 1) with a wall on its right end (x 2 to 3, up to y -3).
        let rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
            vec![
                DVec2::new(x0, y0),
                DVec2::new(x1, y0),
                DVec2::new(x1, y1),
                DVec2::new(x0, y1),
            ]
        };
        let mut level = LevelGeometry::<Space2>::new();
        level.add_polygons(&[rect(-3.0, 0.0, 3.0, 1.0), rect(2.0, -3.0, 3.0, 0.0)], 0.4);
        let points = [
            (0.0, -0.3),
            (1.7, -0.3),
            (1.8, -0.15),
            (-3.2, -0.2),
            (-3.1, 0.5),
            (1.8, -3.2),
        ];
        let region = (DVec2::new(-5.0, -5.0), DVec2::new(5.0, 3.0));
        check(level, region, 1.0 / 2.5, &points.map(|(x, y)| DVec2::new(x, y)));
        // The same in 3D, y up, 3 deep in z.
        let mut level = LevelGeometry::<Space3>::new();
        let mut mesh = cube(DVec3::new(-3.0, -1.0, -3.0), DVec3::new(3.0, 0.0, 3.0));
        mesh.extend(cube(DVec3::new(2.0, 0.0, -3.0), DVec3::new(3.0, 3.0, 3.0)));
        level.add_mesh(&mesh, 0.5);
        let points = [
            (0.0, 0.3, 0.0),
            (1.7, 0.3, 0.0),
            (1.8, 0.15, 0.1),
            (-3.2, 0.2, 0.0),
            (-3.1, -0.5, 0.2),
            (1.8, 3.2, 0.0),
        ];
        let region = (DVec3::new(-4.5, -2.5, -1.5), DVec3::new(4.0, 4.0, 1.5));
        check(level, region, 1.0 / 2.0, &points.map(|(x, y, z)| DVec3::new(x, y, z)));
    }

    /// A turned box's share of a neighbourhood beside a face and at a corner, and a disc's and
    /// a small ball's, against the kernel summed over them (2D and 3D), and the box's gradient
    /// against the share's central differences; inside, the share on the nearest face. The
    /// plane through the nearest point gives 0.19 at the 2D corner point below (the sum: 0.07).
    #[test]
    fn boxes_and_balls_take_their_share_of_the_kernel() {
        let wall = crate::kernels::wall_fraction_table::<Space2>();
        let ball = crate::kernels::ball_fraction_table::<Space2>();
        let h = 1.0;
        let square = Collider::<Space2>::fixed(
            Shape::Box {
                half_extents: DVec2::new(2.0, 1.0),
            },
            DVec2::new(0.5, -0.5),
            TURN_30,
        );
        let at = |local: DVec2| square.centre + rotate::<Space2>(&TURN_30, local, false);
        for local in [
            DVec2::new(0.0, 1.3),
            DVec2::new(2.2, 1.2),
            DVec2::new(2.02, 1.03),
            DVec2::new(2.1, -0.9),
        ] {
            let p = at(local);
            let (share, gradient): (f64, DVec2) = square.wall_term(&wall, &ball, p, h).expect("within h");
            let sum = share_by_sum(&square, p, h);
            assert!((share - sum).abs() < 0.01, "at {local}: {share} against {sum}");
            for axis in 0..2 {
                let mut e = DVec2::ZERO;
                e[axis] = 1e-4;
                let slope = (square.wall_term(&wall, &ball, p + e, h).unwrap().0
                    - square.wall_term(&wall, &ball, p - e, h).unwrap().0)
                    / 2e-4;
                assert!(
                    (gradient[axis] - slope).abs() < 0.02,
                    "at {local}, axis {axis}: {gradient} against {slope}"
                );
            }
        }
        let disc = Collider::<Space2>::fixed(Shape::Ball { radius: 1.3 }, DVec2::new(-3.0, 2.0), TURN_30);
        for p in [DVec2::new(-3.0, 3.3), DVec2::new(-1.5, 2.1), DVec2::new(-3.5, 0.2)] {
            let share = disc.wall_term(&wall, &ball, p, h).expect("within h").0;
            let sum = share_by_sum(&disc, p, h);
            assert!((share - sum).abs() < 0.01, "disc at {p}: {share} against {sum}");
        }
        let inside = square.wall_term(&wall, &ball, at(DVec2::new(1.0, 0.8)), h).unwrap().0;
        let on_face = square.wall_term(&wall, &ball, at(DVec2::new(1.0, 1.0)), h).unwrap().0;
        assert!(
            (inside - on_face).abs() < 1e-9,
            "inside {inside}, on the face {on_face}"
        );
        assert!(square.wall_term(&wall, &ball, at(DVec2::new(0.0, 2.01)), h).is_none());
        let wall = crate::kernels::wall_fraction_table::<Space3>();
        let ball = crate::kernels::ball_fraction_table::<Space3>();
        let cube = Collider::<Space3>::fixed(
            Shape::Box {
                half_extents: DVec3::new(1.0, 1.0, 1.0),
            },
            DVec3::ZERO,
            [0.0, 0.0, 0.0, 1.0],
        );
        let small = Collider::<Space3>::fixed(
            Shape::Ball { radius: 0.6 },
            DVec3::new(3.0, 0.0, 0.0),
            [0.0, 0.0, 0.0, 1.0],
        );
        for p in [DVec3::new(3.0, 0.6, 0.0), DVec3::new(3.5, 0.5, 0.3)] {
            let share = small.wall_term(&wall, &ball, p, h).expect("within h").0;
            let sum = share_by_sum(&small, p, h);
            assert!((share - sum).abs() < 0.01, "ball at {p}: {share} against {sum}");
        }
        for p in [
            DVec3::new(0.0, 1.3, 0.0),
            DVec3::new(1.2, 1.2, 1.2),
            DVec3::new(1.1, 1.3, 0.0),
        ] {
            let share = cube.wall_term(&wall, &ball, p, h).expect("within h").0;
            let sum = share_by_sum(&cube, p, h);
            assert!((share - sum).abs() < 0.01, "at {p}: {share} against {sum}");
        }
    }
}
