//! The tank, the box from `bounds_min` to `bounds_max` the particles are kept in: its walls'
//! part in the position-based density constraint, and how each step keeps the particles inside.

use crate::kernels::{wall_fraction, WALL_SAMPLES};
use crate::params::FluidParams;
use crate::space::Space;

/// What the tank's walls within `h` of `p` add to its density constraint, as the colliders'
/// term does (fluid at rest beyond each, counted `wall_fill` times): the sum of their shares of
/// a full neighbourhood, and its gradient (each wall's normal into the tank times its slope),
/// as the GPU's `tank_walls`. Without them the fluid near the floor and the walls lacks
/// neighbours, and is squeezed until it counts as dense enough (a settled 3D column of the
/// realtime preset keeps about half its height: `tests/settled_columns.rs`).
pub(super) fn tank_walls<S: Space>(
    params: &FluidParams<S>,
    wall: &[f64; WALL_SAMPLES],
    p: S::Vector,
    h: f64,
) -> (f64, S::Vector) {
    let (mut share, mut gradient) = (0.0, S::splat(0.0));
    if params.wall_fill <= 0.0 {
        return (share, gradient);
    }
    for axis in 0..S::DIM {
        for (sign, d) in [
            (1.0, p[axis] - params.bounds_min[axis]),
            (-1.0, params.bounds_max[axis] - p[axis]),
        ] {
            let d = d.max(0.0);
            if d < h {
                let (fraction, slope) = wall_fraction(wall, d, h);
                share += fraction;
                gradient[axis] += sign * slope;
            }
        }
    }
    (share * params.wall_fill, gradient * params.wall_fill)
}

/// `x` put back inside the tank, and `v` turned back from each wall `x` had passed, keeping
/// `collision_damping` of its speed across it: the force-based step's wall bounce.
pub(super) fn bounce_off_walls<S: Space>(
    params: &FluidParams<S>,
    mut x: S::Vector,
    mut v: S::Vector,
) -> (S::Vector, S::Vector) {
    let damping = params.collision_damping;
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
    for axis in 0..S::DIM {
        p[axis] = p[axis].clamp(params.bounds_min[axis], params.bounds_max[axis]);
    }
    p
}

/// `v` of a particle at `p` reflected on each wall `p` lies on that it points out of, keeping
/// `collision_damping` of it: the position-based step's wall bounce.
pub(super) fn turn_back<S: Space>(params: &FluidParams<S>, p: S::Vector, mut v: S::Vector) -> S::Vector {
    for axis in 0..S::DIM {
        let outwards = (p[axis] <= params.bounds_min[axis] && v[axis] < 0.0)
            || (p[axis] >= params.bounds_max[axis] && v[axis] > 0.0);
        if outwards {
            v[axis] = -v[axis] * params.collision_damping;
        }
    }
    v
}
