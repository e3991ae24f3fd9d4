//! Colliders: solid shapes in the fluid (the scene's physics bodies), as signed distance
//! functions. A particle's move is swept against them (so it cannot pass through a wall
//! thinner than its step), what is still inside is pushed out, and the velocity relative to the
//! surface loses its inward part (with the walls' damping) and part of its tangential part (the
//! friction). The momentum this takes from the particles is summed per body, for the bodies
//! the fluid pushes back. The GPU passes (`shaders/colliders.glsl`) run the same steps in f32.

use glam::DVec3;

use crate::kernels::{ball_fraction, wall_fraction, WALL_SAMPLES};
use crate::space::Space;

/// Most colliders one simulation takes; past it the rest are left out (with a warning).
pub const MAX_COLLIDERS: usize = 256;
/// Most polygon vertices (2D) or hull planes (3D) all colliders together take.
pub const MAX_COLLIDER_VERTICES: usize = 8192;
/// Particle centres are kept this fraction of `h` outside every shape: the skin that a
/// zero-thickness segment gets, and the band in which a particle counts as touching.
pub const COLLIDER_MARGIN_FRACTION: f64 = 0.05;
/// Most sphere-tracing steps a particle's move takes against one collider; a move not finished
/// by then stops where it got to (it never ends past a wall).
pub const MAX_SWEEP_STEPS: u32 = 16;
/// The finite-difference step of a shape's normal, as a fraction of `h`.
pub const NORMAL_STEP_FRACTION: f64 = 1.0e-3;
/// A collider's body slot when no body takes the fluid's push (static and kinematic bodies,
/// or coupling turned off).
pub const NO_BODY: u32 = u32::MAX;

/// The geometry of one collider in its own frame (scale already applied). The GPU kind of each
/// variant is [`Shape::kind`].
#[derive(Clone, Debug, PartialEq)]
pub enum Shape<S: Space> {
    /// A circle (2D) or sphere (3D) about the origin.
    Ball {
        /// Radius.
        radius: f64,
    },
    /// A box about the origin.
    Box {
        /// Half its size on each axis.
        half_extents: S::Vector,
    },
    /// The points within `radius` of the segment from `-half_height` to `half_height` on y.
    Capsule {
        /// Radius.
        radius: f64,
        /// Half the length of the inner segment.
        half_height: f64,
    },
    /// A cylinder about the y axis (3D).
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half its height.
        half_height: f64,
    },
    /// Everything on the far side of a plane (line in 2D): solid where `dot(normal, x) <
    /// offset` (Godot's world boundary: the normal points to the free side).
    HalfSpace {
        /// Unit normal, towards the free side.
        normal: S::Vector,
        /// The plane's distance from the origin along the normal.
        offset: f64,
    },
    /// A solid simple polygon (2D, concave allowed), vertices in order.
    Polygon {
        /// The outline.
        vertices: Vec<S::Vector>,
    },
    /// Hollow segments (2D), as pairs of end points: no inside, only the skin.
    Segments {
        /// `[a0, b0, a1, b1, ...]`.
        points: Vec<S::Vector>,
    },
    /// A convex solid (3D): the points behind every plane.
    ConvexHull {
        /// `(outward unit normal, offset)`: solid where `dot(normal, x) <= offset` for all.
        planes: Vec<(S::Vector, f64)>,
    },
}

impl<S: Space> Shape<S> {
    /// The shape's kind as the GPU numbers it.
    pub fn kind(&self) -> u32 {
        match self {
            Shape::Ball { .. } => 0,
            Shape::Box { .. } => 1,
            Shape::Capsule { .. } => 2,
            Shape::Cylinder { .. } => 3,
            Shape::HalfSpace { .. } => 4,
            Shape::Polygon { .. } => 5,
            Shape::Segments { .. } => 6,
            Shape::ConvexHull { .. } => 7,
        }
    }

    /// The GPU kind names, in [`Shape::kind`] order.
    pub const KIND_NAMES: [&'static str; 8] = [
        "BALL",
        "BOX",
        "CAPSULE",
        "CYLINDER",
        "HALF_SPACE",
        "POLYGON",
        "SEGMENTS",
        "CONVEX_HULL",
    ];

    /// Polygon vertices, segment end points or hull planes: what the shape keeps in the
    /// shared vertex table, as `vec4`s.
    pub fn table_entries(&self) -> Vec<[f64; 4]> {
        match self {
            Shape::Polygon { vertices: v } | Shape::Segments { points: v } => {
                v.iter().map(|p| lanes::<S>(*p, 0.0)).collect()
            }
            Shape::ConvexHull { planes } => planes.iter().map(|(n, d)| lanes::<S>(*n, *d)).collect(),
            _ => Vec::new(),
        }
    }

    /// The shape's numbers for the GPU's `extents` (see the shader's `shape_distance`).
    pub fn extents(&self) -> [f64; 4] {
        match self {
            Shape::Ball { radius } => [*radius, 0.0, 0.0, 0.0],
            Shape::Box { half_extents } => lanes::<S>(*half_extents, 0.0),
            Shape::Capsule { radius, half_height } | Shape::Cylinder { radius, half_height } => {
                [*radius, *half_height, 0.0, 0.0]
            }
            Shape::HalfSpace { normal, offset } => lanes::<S>(*normal, *offset),
            _ => [0.0; 4],
        }
    }

    /// How far from the origin the shape reaches (infinite for a half space).
    pub fn bounding_radius(&self) -> f64 {
        let length = |v: S::Vector| S::dot(v, v).sqrt();
        match self {
            Shape::Ball { radius } => *radius,
            Shape::Box { half_extents } => length(*half_extents),
            Shape::Capsule { radius, half_height } => radius + half_height,
            Shape::Cylinder { radius, half_height } => radius.hypot(*half_height),
            Shape::HalfSpace { .. } | Shape::ConvexHull { .. } => f64::INFINITY,
            Shape::Polygon { vertices: v } | Shape::Segments { points: v } => {
                v.iter().map(|&p| length(p)).fold(0.0, f64::max)
            }
        }
    }

    /// Signed distance from the shape's surface at `q` (in the shape's frame): negative inside.
    /// Exact for every kind but the hull, whose plane maximum is a lower bound outside.
    pub fn distance(&self, q: S::Vector) -> f64 {
        let length = |v: S::Vector| S::dot(v, v).sqrt();
        match self {
            Shape::Ball { radius } => length(q) - radius,
            Shape::Box { half_extents } => {
                let (mut outside, mut inside) = (0.0, f64::NEG_INFINITY);
                for axis in 0..S::DIM {
                    let d = q[axis].abs() - half_extents[axis];
                    outside += d.max(0.0) * d.max(0.0);
                    inside = inside.max(d);
                }
                outside.sqrt() + inside.min(0.0)
            }
            Shape::Capsule { radius, half_height } => {
                let mut p = q;
                p[1] -= q[1].clamp(-half_height, *half_height);
                length(p) - radius
            }
            Shape::Cylinder { radius, half_height } => {
                let radial = (q[0] * q[0] + if S::DIM == 3 { q[2] * q[2] } else { 0.0 }).sqrt() - radius;
                let axial = q[1].abs() - half_height;
                radial.max(axial).min(0.0) + radial.max(0.0).hypot(axial.max(0.0))
            }
            Shape::HalfSpace { normal, offset } => S::dot(*normal, q) - offset,
            Shape::Polygon { vertices } => polygon_distance::<S>(vertices, q),
            Shape::Segments { points } => points
                .chunks_exact(2)
                .map(|ab| segment_distance::<S>(ab[0], ab[1], q))
                .fold(f64::INFINITY, f64::min),
            Shape::ConvexHull { planes } => planes
                .iter()
                .map(|(n, d)| S::dot(*n, q) - d)
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }
}

/// A vector of the dimension in the first lanes of a `vec4`, `w` in the last.
fn lanes<S: Space>(v: S::Vector, w: f64) -> [f64; 4] {
    let mut out = [0.0, 0.0, 0.0, w];
    for (axis, lane) in out.iter_mut().enumerate().take(S::DIM) {
        *lane = v[axis];
    }
    out
}

/// Distance from `q` to the segment `a`-`b`.
fn segment_distance<S: Space>(a: S::Vector, b: S::Vector, q: S::Vector) -> f64 {
    let (ab, aq) = (b - a, q - a);
    let t = (S::dot(aq, ab) / S::dot(ab, ab).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    let d = aq - ab * t;
    S::dot(d, d).sqrt()
}

/// Signed distance to a simple polygon (2D): the nearest edge's distance, negative where an
/// upward ray from `q` crosses the outline an odd number of times.
fn polygon_distance<S: Space>(vertices: &[S::Vector], q: S::Vector) -> f64 {
    let mut nearest = f64::INFINITY;
    let mut inside = false;
    let n = vertices.len();
    for i in 0..n {
        let (a, b) = (vertices[i], vertices[(i + 1) % n]);
        nearest = nearest.min(segment_distance::<S>(a, b, q));
        // The edge straddles q's vertical line and lies above q (half-open in x, so a vertex
        // on the line counts once).
        if (a[0] <= q[0]) != (b[0] <= q[0]) {
            let y = a[1] + (q[0] - a[0]) * (b[1] - a[1]) / (b[0] - a[0]);
            if y > q[1] {
                inside = !inside;
            }
        }
    }
    if inside {
        -nearest
    } else {
        nearest
    }
}

/// A rotation of the dimension: `[cos, sin, 0, 0]` in 2D (x towards y), a unit quaternion
/// `[x, y, z, w]` in 3D.
pub type Rotation = [f64; 4];

/// `r` applied to `v` (`inverse`: its inverse).
fn rotate<S: Space>(r: &Rotation, v: S::Vector, inverse: bool) -> S::Vector {
    let mut out = v;
    if S::DIM == 2 {
        let s = if inverse { -r[1] } else { r[1] };
        out[0] = r[0] * v[0] - s * v[1];
        out[1] = s * v[0] + r[0] * v[1];
    } else {
        let sign = if inverse { -1.0 } else { 1.0 };
        let u = DVec3::new(r[0] * sign, r[1] * sign, r[2] * sign);
        let x = DVec3::new(v[0], v[1], v[2]);
        let t = 2.0 * u.cross(x);
        let y = x + r[3] * t + u.cross(t);
        (out[0], out[1], out[2]) = (y.x, y.y, y.z);
    }
    out
}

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

impl Shape<crate::space::Space3> {
    /// The convex hull of `points` (3D) as its face planes: every plane through three of the
    /// points with all the others behind it (within 1e-9 of the points' extent), coplanar
    /// faces merged. Brute force over triples, for the few dozen points of a collision hull,
    /// computed only when the shape changes; `None` when the points span no volume.
    pub fn convex_hull(points: &[DVec3]) -> Option<Self> {
        let extent = points.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        let tolerance = 1e-9 * extent.max(f64::MIN_POSITIVE);
        let mut planes: Vec<(DVec3, f64)> = Vec::new();
        for i in 0..points.len() {
            for j in i + 1..points.len() {
                for k in j + 1..points.len() {
                    let n = (points[j] - points[i]).cross(points[k] - points[i]);
                    if n.length() <= tolerance * tolerance.max(extent) {
                        continue;
                    }
                    let n = n.normalize();
                    for n in [n, -n] {
                        let d = n.dot(points[i]);
                        let behind = points.iter().all(|p| n.dot(*p) <= d + tolerance);
                        let known = planes
                            .iter()
                            .any(|(m, e)| m.dot(n) > 1.0 - 1e-9 && (e - d).abs() <= tolerance);
                        if behind && !known {
                            planes.push((n, d));
                        }
                    }
                }
            }
        }
        (planes.len() >= 4).then_some(Shape::ConvexHull { planes })
    }
}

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

    /// Signed distance from the surface at `x` (fluid frame).
    pub fn distance(&self, x: S::Vector) -> f64 {
        self.shape.distance(rotate::<S>(&self.rotation, x - self.centre, true))
    }

    /// The outward unit normal at `x`: the distance's central-difference gradient with step
    /// `step` (any unit vector where it vanishes).
    pub fn normal(&self, x: S::Vector, step: f64) -> S::Vector {
        let mut g = S::splat(0.0);
        for axis in 0..S::DIM {
            let mut e = S::splat(0.0);
            e[axis] = step;
            g[axis] = self.distance(x + e) - self.distance(x - e);
        }
        let len = S::dot(g, g).sqrt();
        if len > 0.0 {
            g / len
        } else {
            let mut up = S::splat(0.0);
            up[1] = -1.0;
            up
        }
    }

    /// What this collider adds to the density constraint of a particle at `p`, as fluid at
    /// rest filling it would: the share of a full neighbourhood it takes (`wall` and `ball` are
    /// [`crate::kernels::wall_fraction_table`] and [`crate::kernels::ball_fraction_table`]),
    /// and that share's gradient in `p`; `None` beyond `h`. A ball takes its own table. A box
    /// takes the product over its axes of the kernel's share between its two faces, exact for
    /// a separable kernel and within 2% of spiky²'s at a corner, where the plane through the
    /// nearest point counts two to three times too much (and a floating box floats too high);
    /// other shapes take that plane. A particle inside counts as on the surface.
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

    /// Whether the segment `a`-`b` passes within `reach` of the shape's bounding sphere.
    pub(crate) fn near(&self, a: S::Vector, b: S::Vector, reach: f64) -> bool {
        let radius = self.shape.bounding_radius();
        radius.is_infinite() || segment_distance::<S>(a, b, self.centre) <= radius + reach
    }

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
    use crate::space::{Space2, Space3};
    use glam::{DVec2, DVec3};

    const TURN_30: Rotation = [0.866_025_403_784_438_6, 0.5, 0.0, 0.0];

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

    /// A turned box's share of a neighbourhood beside a face and at a corner, and a disc's and
    /// a small ball's, against the kernel summed over them (2D and 3D), and the box's gradient
    /// against the share's central differences; inside, the share on the nearest face. The plane through the nearest point gives 0.19 at the 2D corner point
    /// below (the sum: 0.07).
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

    /// The GPU's shape numbers (generated from `KIND_NAMES`) are `kind()`'s.
    #[test]
    fn kind_numbers_follow_their_names() {
        let shapes = [
            Shape::<Space3>::Ball { radius: 1.0 },
            Shape::Box {
                half_extents: DVec3::ONE,
            },
            Shape::Capsule {
                radius: 1.0,
                half_height: 1.0,
            },
            Shape::Cylinder {
                radius: 1.0,
                half_height: 1.0,
            },
            Shape::HalfSpace {
                normal: DVec3::Y,
                offset: 0.0,
            },
            Shape::Polygon { vertices: vec![] },
            Shape::Segments { points: vec![] },
            Shape::ConvexHull { planes: vec![] },
        ];
        let kinds: Vec<u32> = shapes.iter().map(Shape::kind).collect();
        assert_eq!(kinds, (0..Shape::<Space3>::KIND_NAMES.len() as u32).collect::<Vec<_>>());
        assert_eq!(Shape::<Space3>::KIND_NAMES[7], "CONVEX_HULL");
    }

    #[test]
    fn distances_of_the_2d_shapes() {
        let ball = Shape::<Space2>::Ball { radius: 2.0 };
        assert!((ball.distance(DVec2::new(3.0, 4.0)) - 3.0).abs() < 1e-12);
        let square = Shape::<Space2>::Box {
            half_extents: DVec2::new(1.0, 2.0),
        };
        assert!((square.distance(DVec2::new(0.5, 0.0)) + 0.5).abs() < 1e-12);
        assert!((square.distance(DVec2::new(4.0, 6.0)) - 5.0).abs() < 1e-12);
        let capsule = Shape::<Space2>::Capsule {
            radius: 1.0,
            half_height: 2.0,
        };
        assert!((capsule.distance(DVec2::new(0.0, 5.0)) - 2.0).abs() < 1e-12);
        assert!((capsule.distance(DVec2::new(3.0, 1.0)) - 2.0).abs() < 1e-12);
        // An L: concave corner at (1, 1).
        let l = Shape::<Space2>::Polygon {
            vertices: [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (1.0, 1.0), (1.0, 2.0), (0.0, 2.0)]
                .iter()
                .map(|&(x, y)| DVec2::new(x, y))
                .collect(),
        };
        assert!((l.distance(DVec2::new(0.5, 0.5)) + 0.5).abs() < 1e-12);
        assert!((l.distance(DVec2::new(1.5, 1.5)) - 0.5).abs() < 1e-12);
        assert!((l.distance(DVec2::new(3.0, 2.0)) - 2.0f64.sqrt()).abs() < 1e-12);
        let ground = Shape::<Space2>::HalfSpace {
            normal: DVec2::new(0.0, -1.0),
            offset: -10.0,
        };
        assert!((ground.distance(DVec2::new(3.0, 12.0)) + 2.0).abs() < 1e-12);
        let wire = Shape::<Space2>::Segments {
            points: vec![DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0)],
        };
        assert!((wire.distance(DVec2::new(2.0, -3.0)) - 3.0).abs() < 1e-12);
    }

    #[test]
    fn distances_of_the_3d_shapes() {
        let cylinder = Shape::<Space3>::Cylinder {
            radius: 1.0,
            half_height: 2.0,
        };
        assert!((cylinder.distance(DVec3::new(0.0, 0.0, 3.0)) - 2.0).abs() < 1e-12);
        assert!((cylinder.distance(DVec3::new(0.0, 1.5, 0.0)) + 0.5).abs() < 1e-12);
        let cube = Shape::<Space3>::ConvexHull {
            planes: (0..3)
                .flat_map(|axis| {
                    [1.0, -1.0].map(|s| {
                        let mut n = DVec3::ZERO;
                        n[axis] = s;
                        (n, 1.0)
                    })
                })
                .collect(),
        };
        assert!((cube.distance(DVec3::new(0.5, 0.0, 0.0)) + 0.5).abs() < 1e-12);
        assert!((cube.distance(DVec3::new(0.0, 3.0, 0.0)) - 2.0).abs() < 1e-12);
    }

    #[test]
    fn rotation_and_surface_velocity() {
        let mut c = Collider::<Space2>::fixed(
            Shape::Box {
                half_extents: DVec2::new(2.0, 0.5),
            },
            DVec2::new(10.0, 0.0),
            TURN_30,
        );
        // The box's long axis is turned 30 degrees from x towards y.
        let along = DVec2::new(TURN_30[0], TURN_30[1]) * 1.9;
        assert!(c.distance(DVec2::new(10.0, 0.0) + along) < 0.0);
        assert!(c.distance(DVec2::new(11.9, 0.0)) > 0.0);
        c.angular_velocity = DVec3::new(0.0, 0.0, 2.0);
        assert!((c.velocity_at(DVec2::new(10.0, 1.0)) - DVec2::new(-2.0, 0.0)).length() < 1e-12);
        let q = Collider::<Space3>::fixed(
            Shape::Ball { radius: 1.0 },
            DVec3::ZERO,
            // 90 degrees about z: x goes to y.
            [
                0.0,
                0.0,
                std::f64::consts::FRAC_1_SQRT_2,
                std::f64::consts::FRAC_1_SQRT_2,
            ],
        );
        let turned = rotate::<Space3>(&q.rotation, DVec3::X, false);
        assert!((turned - DVec3::Y).length() < 1e-12);
        assert!((rotate::<Space3>(&q.rotation, turned, true) - DVec3::X).length() < 1e-12);
    }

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

    #[test]
    fn hull_of_a_cube_and_rigid_motions() {
        let corners: Vec<DVec3> = (0..8)
            .map(|k| DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, (k >> 2) as f64) * 2.0 - 1.0)
            .collect();
        let Some(Shape::ConvexHull { planes }) = Shape::<Space3>::convex_hull(&corners) else {
            panic!("no hull");
        };
        assert_eq!(planes.len(), 6);
        let hull = Shape::<Space3>::ConvexHull { planes };
        assert!((hull.distance(DVec3::new(0.5, 0.0, 0.0)) + 0.5).abs() < 1e-12);
        assert!(Shape::<Space3>::convex_hull(&corners[..4]).is_none(), "flat: no volume");
        let quarter = [
            0.0,
            0.0,
            std::f64::consts::FRAC_1_SQRT_2,
            std::f64::consts::FRAC_1_SQRT_2,
        ];
        let still = [0.0, 0.0, 0.0, 1.0];
        let (v, w) = rigid_motion::<Space3>((DVec3::ZERO, still), (DVec3::X, quarter), 0.5);
        assert!((v - DVec3::X * 2.0).length() < 1e-12);
        assert!((w - DVec3::Z * std::f64::consts::PI).length() < 1e-9, "{w}");
        let (_, w) = rigid_motion::<Space2>((DVec2::ZERO, TURN_30), (DVec2::ZERO, [1.0, 0.0, 0.0, 0.0]), 1.0);
        assert!((w.z + std::f64::consts::PI / 6.0).abs() < 1e-12);
    }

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
