//! The tank, the box from `bounds_min` to `bounds_max` the particles are kept in: its walls'
//! part in the position-based density constraint, and how each step keeps the particles inside.
//! Open bounds (`FluidParams::open_bounds`) have no walls: each of these leaves the particle be.

use crate::kernels::{wall_fraction, WALL_SAMPLES};
use crate::params::FluidParams;
use crate::space::Space;

/// What the tank's walls within `h` of `p` add to its density constraint, as the colliders'
/// term does (fluid at rest beyond them, counted `wall_fill` times): the share of a full
/// neighbourhood outside the tank, and its gradient, as the GPU's `tank_walls`. The share inside
/// is the product over the axes of the share between each axis' two walls, as a box collider's
/// (exact for a separable kernel); a sum of the walls' shares would count a corner's twice.
/// Without the walls the fluid near the floor and the walls lacks neighbours, and is squeezed
/// until it counts as dense enough (a settled 3D column of the realtime preset keeps about half
/// its height: `tests/settled_columns.rs`).
pub(super) fn tank_walls<S: Space>(
    params: &FluidParams<S>,
    wall: &[f64; WALL_SAMPLES],
    p: S::Vector,
    h: f64,
) -> (f64, S::Vector) {
    if params.wall_fill <= 0.0 || params.open_bounds {
        return (0.0, S::splat(0.0));
    }
    // Per axis: the share between its two walls, and that share's derivative along the axis.
    let (mut inside, mut slopes) = (S::splat(1.0), S::splat(0.0));
    for axis in 0..S::DIM {
        for (sign, d) in [
            (1.0, p[axis] - params.bounds_min[axis]),
            (-1.0, params.bounds_max[axis] - p[axis]),
        ] {
            let d = d.max(0.0);
            if d < h {
                let (fraction, slope) = wall_fraction(wall, d, h);
                inside[axis] -= fraction;
                slopes[axis] -= sign * slope;
            }
        }
    }
    let mut gradient = S::splat(0.0);
    for axis in 0..S::DIM {
        // The outside share's derivative: minus the inside product's.
        gradient[axis] = -slopes[axis];
        for other in (0..S::DIM).filter(|&other| other != axis) {
            gradient[axis] *= inside[other];
        }
    }
    let share = 1.0 - (0..S::DIM).map(|axis| inside[axis]).product::<f64>();
    (share * params.wall_fill, gradient * params.wall_fill)
}

/// The box a collider's swept move keeps a particle in: the tank's, or everywhere when the
/// bounds are open.
pub(super) fn move_bounds<S: Space>(params: &FluidParams<S>) -> (S::Vector, S::Vector) {
    if params.open_bounds {
        (S::splat(f64::NEG_INFINITY), S::splat(f64::INFINITY))
    } else {
        (params.bounds_min, params.bounds_max)
    }
}

/// `x` put back inside the tank, and `v` turned back from each wall `x` had passed, keeping
/// `collision_damping` of its speed across it: the force-based step's wall bounce.
pub(super) fn bounce_off_walls<S: Space>(
    params: &FluidParams<S>,
    mut x: S::Vector,
    mut v: S::Vector,
) -> (S::Vector, S::Vector) {
    let damping = params.collision_damping;
    if params.open_bounds {
        return (x, v);
    }
    for axis in 0..S::DIM {
        if x[axis] < params.bounds_min[axis] {
            x[axis] = params.bounds_min[axis];
            v[axis] = v[axis].abs() * damping;
        } else if x[axis] > params.bounds_max[axis] {
            x[axis] = params.bounds_max[axis];
            v[axis] = -v[axis].abs() * damping;
        }
    }
    (x, v)
}

/// `p` clamped into the tank: how far a position-based correction may move a particle.
pub(super) fn keep_inside<S: Space>(params: &FluidParams<S>, mut p: S::Vector) -> S::Vector {
    if params.open_bounds {
        return p;
    }
    for axis in 0..S::DIM {
        p[axis] = p[axis].clamp(params.bounds_min[axis], params.bounds_max[axis]);
    }
    p
}

/// `v` of a particle at `p` reflected on each wall `p` lies on that it points out of, keeping
/// `collision_damping` of it: the position-based step's wall bounce.
pub(super) fn turn_back<S: Space>(params: &FluidParams<S>, p: S::Vector, mut v: S::Vector) -> S::Vector {
    if params.open_bounds {
        return v;
    }
    for axis in 0..S::DIM {
        let outwards = (p[axis] <= params.bounds_min[axis] && v[axis] < 0.0)
            || (p[axis] >= params.bounds_max[axis] && v[axis] > 0.0);
        if outwards {
            v[axis] = -v[axis] * params.collision_damping;
        }
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernels::wall_fraction_table;
    use crate::space::{Space2, Space3};
    use glam::{DVec2, DVec3};

    /// On a wall a particle's kernel is half outside; in a 2D corner three quarters, in a 3D
    /// corner seven eighths (a sum of the walls' shares would give 1 and 1.5); the gradient
    /// is the share's by finite differences.
    #[test]
    fn walls_multiply_at_the_corners() {
        let h = 1.0;
        let flat = FluidParams::<Space2> {
            bounds_max: DVec2::new(10.0, 10.0),
            ..FluidParams::<Space2>::realtime()
        };
        let wall2 = wall_fraction_table::<Space2>();
        assert!((tank_walls(&flat, &wall2, DVec2::new(5.0, 0.0), h).0 - 0.5).abs() < 1e-6);
        assert!((tank_walls(&flat, &wall2, DVec2::new(0.0, 0.0), h).0 - 0.75).abs() < 1e-6);
        let cube = FluidParams::<Space3> {
            bounds_max: DVec3::splat(10.0),
            ..FluidParams::<Space3>::realtime()
        };
        let wall3 = wall_fraction_table::<Space3>();
        assert!((tank_walls(&cube, &wall3, DVec3::ZERO, h).0 - 0.875).abs() < 1e-6);
        let p = DVec3::new(0.3, 0.45, 9.6);
        let (_, gradient) = tank_walls(&cube, &wall3, p, h);
        let step = 1e-3 * h / (WALL_SAMPLES - 1) as f64;
        for axis in 0..3 {
            let mut e = DVec3::ZERO;
            e[axis] = step;
            let difference =
                (tank_walls(&cube, &wall3, p + e, h).0 - tank_walls(&cube, &wall3, p - e, h).0) / (2.0 * step);
            assert!(
                (difference - gradient[axis]).abs() < 1e-6,
                "axis {axis}: {difference} against {}",
                gradient[axis]
            );
        }
    }
}
