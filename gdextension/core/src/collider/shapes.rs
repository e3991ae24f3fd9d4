//! The shapes in their own frame, their signed distances, and a collider's distance and normal
//! in the fluid's frame.

use glam::DVec3;

use std::sync::Arc;

use super::distance_grid::DistanceGrid;
use super::Collider;
use crate::space::Space;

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
    /// Level geometry baked into a signed distance grid (shared: it is large and rarely
    /// changes).
    Grid {
        /// The grid, in the shape's frame.
        grid: Arc<DistanceGrid<S>>,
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
            Shape::Grid { .. } => 8,
        }
    }

    /// The GPU kind names, in [`Shape::kind`] order.
    pub const KIND_NAMES: [&'static str; 9] = [
        "BALL",
        "BOX",
        "CAPSULE",
        "CYLINDER",
        "HALF_SPACE",
        "POLYGON",
        "SEGMENTS",
        "CONVEX_HULL",
        "GRID",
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
            Shape::Grid { grid } => lanes::<S>(grid.origin, grid.cell),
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
            Shape::Grid { grid } => grid.bounding_radius(),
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
            Shape::Grid { grid } => grid.distance(q),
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
pub(super) fn rotate<S: Space>(r: &Rotation, v: S::Vector, inverse: bool) -> S::Vector {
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

/// The rotation `b` then `a`.
pub(super) fn compose<S: Space>(a: &Rotation, b: &Rotation) -> Rotation {
    if S::DIM == 2 {
        [a[0] * b[0] - a[1] * b[1], a[1] * b[0] + a[0] * b[1], 0.0, 0.0]
    } else {
        let q = glam::DQuat::from_array(*a) * glam::DQuat::from_array(*b);
        q.to_array()
    }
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

impl<S: Space> Collider<S> {
    /// Signed distance from the surface at `x` (fluid frame).
    pub fn distance(&self, x: S::Vector) -> f64 {
        self.shape.distance(rotate::<S>(&self.rotation, x - self.centre, true))
    }

    /// The outward unit normal at `x`: the distance's central-difference gradient with step
    /// `step`; where it vanishes, away from the centre, and at the centre up.
    pub fn normal(&self, x: S::Vector, step: f64) -> S::Vector {
        let mut g = S::splat(0.0);
        for axis in 0..S::DIM {
            let mut e = S::splat(0.0);
            e[axis] = step;
            g[axis] = self.distance(x + e) - self.distance(x - e);
        }
        let len = S::dot(g, g).sqrt();
        if len > 0.0 {
            return g / len;
        }
        // The centre of a symmetric shape: away from the centre, and at the centre itself up
        // (2D's y grows down, 3D's up).
        let out_of_centre = x - self.centre;
        let d = S::dot(out_of_centre, out_of_centre).sqrt();
        if d > 0.0 {
            return out_of_centre / d;
        }
        let mut up = S::splat(0.0);
        up[1] = if S::DIM == 2 { -1.0 } else { 1.0 };
        up
    }

    /// Whether the segment `a`-`b` passes within `reach` of the shape's bounding sphere.
    pub(crate) fn near(&self, a: S::Vector, b: S::Vector, reach: f64) -> bool {
        let radius = self.shape.bounding_radius();
        radius.is_infinite() || segment_distance::<S>(a, b, self.centre) <= radius + reach
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collider::{rigid_motion, TURN_30};
    use crate::space::{Space2, Space3};
    use glam::{DVec2, DVec3};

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
            Shape::Grid {
                grid: Arc::new(DistanceGrid {
                    origin: DVec3::ZERO,
                    cell: 1.0,
                    size: [2, 2, 2],
                    values: vec![0.0; 8],
                    shares: Vec::new(),
                }),
            },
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
}
