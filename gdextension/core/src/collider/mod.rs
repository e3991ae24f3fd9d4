//! Colliders: solid shapes in the fluid (the scene's physics bodies), as signed distance
//! functions. A particle's move is swept against them (so it cannot pass through a wall
//! thinner than its step), what is still inside is pushed out, and the velocity relative to the
//! surface loses its inward part (with the walls' damping) and part of its tangential part (the
//! friction). The momentum this takes from the particles is summed per body, for the bodies
//! the fluid pushes back. The GPU passes (`shaders/colliders.glsl`) run the same steps in f32.
//!
//! One file a concern: `shapes` (the shapes, their distances and normals), `swept` (moves
//! against the shapes), `boundary_volume` (a collider's part in the density constraint) and
//! `coupling` (the velocity response and what the fluid gives the bodies), `distance_grid`
//! (level geometry baked into a sampled distance).

use glam::DVec3;

use crate::space::Space;

mod boundary_volume;
mod coupling;
mod distance_grid;
mod shapes;
mod swept;

pub use coupling::{
    angular_impulse, push_share, respond, rigid_motion, BodyPush, BodySum, MAX_PUSH_GRAVITIES, NO_BODY,
};
pub use distance_grid::{DistanceGrid, LevelGeometry, MAX_GRID_POINTS};
pub use shapes::{Rotation, Shape};
pub use swept::{constrain_move, MAX_SWEEP_STEPS};

/// Most colliders one simulation takes; past it the rest are left out (with a warning).
pub const MAX_COLLIDERS: usize = 256;
/// Most polygon vertices (2D) or hull planes (3D) all colliders together take.
pub const MAX_COLLIDER_VERTICES: usize = 8192;
/// Particle centres are kept this fraction of `h` outside every shape: the skin that a
/// zero-thickness segment gets, and the band in which a particle counts as touching.
pub const COLLIDER_MARGIN_FRACTION: f64 = 0.05;
/// The finite-difference step of a shape's normal, as a fraction of `h`.
pub const NORMAL_STEP_FRACTION: f64 = 1.0e-3;
/// The finite-difference step of a distance grid's wall share, as a fraction of `h`: wide
/// enough to even out the kink of the plane through the nearest point where two surfaces are
/// equally near.
pub const GRID_SHARE_STEP_FRACTION: f64 = 0.02;

/// One shape placed in the fluid's frame, with the motion of its body.
#[derive(Clone, Debug, PartialEq)]
pub struct Collider<S: Space> {
    /// The geometry in its own frame.
    pub shape: Shape<S>,
    /// Where the shape's origin is.
    pub centre: S::Vector,
    /// How the shape is turned.
    pub rotation: Rotation,
    /// The body's velocity (length / s).
    pub linear_velocity: S::Vector,
    /// The body's angular velocity (rad/s; 2D: z, positive turning x towards y).
    pub angular_velocity: DVec3,
    /// The body's centre of mass, which it turns about.
    pub centre_of_mass: S::Vector,
    /// The slot the fluid's push on this body is summed in, or [`NO_BODY`].
    pub body: u32,
}

impl<S: Space> Collider<S> {
    /// A still shape at `centre`, turned by `rotation`, that takes no push.
    pub fn fixed(shape: Shape<S>, centre: S::Vector, rotation: Rotation) -> Self {
        Collider {
            shape,
            centre,
            rotation,
            linear_velocity: S::splat(0.0),
            angular_velocity: DVec3::ZERO,
            centre_of_mass: centre,
            body: NO_BODY,
        }
    }
}

/// The collision steps' lengths, from the smoothing radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColliderScale {
    /// The skin particles are kept outside of.
    pub margin: f64,
    /// The normals' finite-difference step.
    pub normal_step: f64,
}

impl ColliderScale {
    /// The lengths for a smoothing radius `h`.
    pub fn new(h: f64) -> Self {
        ColliderScale {
            margin: COLLIDER_MARGIN_FRACTION * h,
            normal_step: NORMAL_STEP_FRACTION * h,
        }
    }
}

/// 30 degrees from x towards y, for the tests.
#[cfg(test)]
const TURN_30: Rotation = [0.866_025_403_784_438_6, 0.5, 0.0, 0.0];
