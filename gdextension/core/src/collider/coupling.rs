//! Coupling with the bodies: their velocity at a point, a particle's velocity response at a
//! contact, and what the fluid gives each body (its impulse and angular impulse).

use glam::DVec3;

use super::{Collider, ColliderScale, Rotation};
use crate::space::Space;

/// A collider's body slot when no body takes the fluid's push (static and kinematic bodies,
/// or coupling turned off).
pub const NO_BODY: u32 = u32::MAX;

/// `(a x b)` of the dimension: the z component in 2D, the vector in 3D.
fn cross<S: Space>(a: S::Vector, b: S::Vector) -> DVec3 {
    if S::DIM == 2 {
        DVec3::new(0.0, 0.0, a[0] * b[1] - a[1] * b[0])
    } else {
        DVec3::new(a[0], a[1], a[2]).cross(DVec3::new(b[0], b[1], b[2]))
    }
}

/// The velocity and angular velocity (rad/s; 2D: z) of a rigid motion from the pose `from`
/// (centre, rotation) to `to` in `dt` seconds: how a body Godot gives no velocity for moved.
pub fn rigid_motion<S: Space>(from: (S::Vector, Rotation), to: (S::Vector, Rotation), dt: f64) -> (S::Vector, DVec3) {
    let linear = (to.0 - from.0) / dt;
    let (a, b) = (from.1, to.1);
    let angular = if S::DIM == 2 {
        // The turn from a to b, in (-pi, pi].
        let turn = (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1]);
        DVec3::Z * turn
    } else {
        let (qa, qb) = (
            glam::DQuat::from_xyzw(a[0], a[1], a[2], a[3]),
            glam::DQuat::from_xyzw(b[0], b[1], b[2], b[3]),
        );
        let (axis, angle) = (qb * qa.conjugate()).to_axis_angle();
        // The short way round.
        let angle = if angle > std::f64::consts::PI {
            angle - std::f64::consts::TAU
        } else {
            angle
        };
        axis * angle
    };
    (linear, angular / dt)
}

impl<S: Space> Collider<S> {
    /// The body's velocity at the point `x`.
    pub fn velocity_at(&self, x: S::Vector) -> S::Vector {
        let r = x - self.centre_of_mass;
        let w = self.angular_velocity;
        let mut v = self.linear_velocity;
        if S::DIM == 2 {
            v[0] -= w.z * r[1];
            v[1] += w.z * r[0];
        } else {
            let spin = w.cross(DVec3::new(r[0], r[1], r[2]));
            (v[0], v[1], v[2]) = (v[0] + spin.x, v[1] + spin.y, v[2] + spin.z);
        }
        v
    }
}

/// What the fluid gave one body over some steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodySum<S: Space> {
    /// The impulse (mass x length / s).
    pub impulse: S::Vector,
    /// The angular impulse about the body's centre of mass (2D: z).
    pub angular_impulse: DVec3,
    /// The sum of the velocities of the particles touching it, one per contact.
    pub contact_velocities: S::Vector,
    /// The number of contacts.
    pub contacts: f64,
}

impl<S: Space> Default for BodySum<S> {
    fn default() -> Self {
        BodySum {
            impulse: S::splat(0.0),
            angular_impulse: DVec3::ZERO,
            contact_velocities: S::splat(0.0),
            contacts: 0.0,
        }
    }
}

impl<S: Space> BodySum<S> {
    /// Adds `other` in.
    pub fn add(&mut self, other: &Self) {
        self.impulse += other.impulse;
        self.angular_impulse += other.angular_impulse;
        self.contact_velocities += other.contact_velocities;
        self.contacts += other.contacts;
    }

    /// The mean velocity of the particles that touched the body, if any did.
    pub fn contact_velocity(&self) -> Option<S::Vector> {
        (self.contacts > 0.0).then(|| self.contact_velocities / self.contacts)
    }
}

/// One particle's part of a body's sum: the body's slot and what it gave.
pub type BodyPush<S> = (u32, BodySum<S>);

/// The most the fluid accelerates a body beyond the speed of the water touching it, in
/// gravities: enough for a body of a fifth of the water's density to rise freely (buoyancy
/// gives it `g (1 / r - 1)`).
pub const MAX_PUSH_GRAVITIES: f64 = 4.0;

/// The share (0 to 1) of `impulse` that a body of `mass` moving at `velocity` takes: it ends
/// no faster along the impulse than it already was, or than the fluid that touched it
/// (`fluid_velocity`) plus `allowance` (`MAX_PUSH_GRAVITIES` g over the time the impulse
/// covers). The pushes arrive a few frames late, while the body went on into the water and
/// compressed it further; without this, a box dropped into water comes out flying.
pub fn push_share<S: Space>(
    impulse: S::Vector,
    mass: f64,
    velocity: S::Vector,
    fluid_velocity: S::Vector,
    allowance: f64,
) -> f64 {
    let size = S::dot(impulse, impulse).sqrt();
    if size <= 0.0 || mass <= 0.0 {
        return 1.0;
    }
    let along = impulse / size;
    let now = S::dot(velocity, along);
    let limit = now.max(S::dot(fluid_velocity, along) + allowance);
    ((limit - now) * mass / size).clamp(0.0, 1.0)
}

/// The velocity of a particle at `p` after its contacts: against each shape whose skin it is
/// in (or within 1% of `h` of), the velocity relative to the surface loses its inward part
/// (keeping `damping` of it, reflected) and `friction` of its tangential part.
/// `touched(collider, change, after)` reports each contact with the change of velocity (0
/// where the particle was not moving inwards) and the velocity after it.
pub fn respond<S: Space>(
    colliders: &[Collider<S>],
    scale: ColliderScale,
    p: S::Vector,
    mut v: S::Vector,
    damping: f64,
    friction: f64,
    mut touched: impl FnMut(&Collider<S>, S::Vector, S::Vector),
) -> S::Vector {
    let touch = scale.margin * 1.2;
    for c in colliders.iter().filter(|c| c.near(p, p, touch)) {
        if c.distance(p) > touch {
            continue;
        }
        let n = c.normal(p, scale.normal_step);
        let surface = c.velocity_at(p);
        let relative = v - surface;
        let inward = S::dot(relative, n);
        let mut after = v;
        if inward < 0.0 {
            let tangential = relative - n * inward;
            after = surface + tangential * (1.0 - friction) - n * (inward * damping);
        }
        touched(c, after - v, after);
        v = after;
    }
    v
}

/// The angular impulse about `c`'s centre of mass of the impulse `j` at `p`.
pub fn angular_impulse<S: Space>(c: &Collider<S>, p: S::Vector, j: S::Vector) -> DVec3 {
    cross::<S>(p - c.centre_of_mass, j)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collider::{constrain_move, Shape};
    use crate::space::Space2;
    use glam::DVec2;

    /// A push takes a body at most to the fluid's speed along it, plus the allowance.
    #[test]
    fn pushes_stop_near_the_fluids_speed() {
        let up = DVec2::new(0.0, -10.0);
        // A body sinking at 3 in still water: the push may stop it and add 1.
        let share = push_share::<Space2>(up, 2.0, DVec2::new(0.0, 3.0), DVec2::ZERO, 1.0);
        assert!((share - 0.8).abs() < 1e-12);
        // Rising with the fluid at 4: it may reach 4.
        let share = push_share::<Space2>(up, 2.0, DVec2::ZERO, DVec2::new(0.0, -4.0), 0.0);
        assert!((share - 0.8).abs() < 1e-12);
        assert_eq!(
            push_share::<Space2>(up, 2.0, DVec2::new(0.0, -5.0), DVec2::ZERO, 1.0),
            0.0
        );
        assert_eq!(
            push_share::<Space2>(up, 0.5, DVec2::new(0.0, 50.0), DVec2::ZERO, 0.0),
            1.0
        );
    }

    /// A particle moving along a surface keeps moving; one that hits it keeps only the damped
    /// bounce, and the momentum it lost is what the body gets.
    #[test]
    fn sliding_goes_on_and_the_response_conserves_momentum() {
        let scale = ColliderScale::new(16.0);
        let mut floor = Collider::<Space2>::fixed(
            Shape::Box {
                half_extents: DVec2::new(100.0, 10.0),
            },
            DVec2::new(0.0, 10.0),
            [1.0, 0.0, 0.0, 0.0],
        );
        floor.body = 0;
        let a = DVec2::new(0.0, -scale.margin);
        let bounds = (DVec2::splat(-1000.0), DVec2::splat(1000.0));
        let end = constrain_move(
            &[floor.clone()],
            scale,
            bounds,
            0.01,
            a,
            a + DVec2::new(5.0, 0.0),
            |_, _, _| {},
        );
        assert!((end - DVec2::new(5.0, -scale.margin)).length() < 1e-9);
        let mut given = DVec2::ZERO;
        let v = respond(&[floor], scale, end, DVec2::new(30.0, 100.0), 0.5, 0.1, |c, dv, _| {
            assert_eq!(c.body, 0);
            given -= dv;
        });
        assert!((v - DVec2::new(27.0, -50.0)).length() < 1e-6, "{v}");
        assert!((given - DVec2::new(3.0, 150.0)).length() < 1e-6, "{given}");
    }
}
