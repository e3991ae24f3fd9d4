//! The handle maths both editors share, over the dimension: where a box's handles stand, what
//! dragging one does to the box, which handle of which box an id names, and the emitter's jet
//! arrow as line segments. Plain maths, no Godot types, so that it is tested without an editor.

use glam::DVec3;
use sph_core::{Region, Space};

/// How many seconds of the jet the emitter's arrow shows: its length is `speed` times this.
pub const JET_ARROW_SECONDS: f64 = 0.25;

/// The handles of one box: a handle at the centre of each face, and in 2D one at each corner too
/// (as a rectangle collision shape has).
pub const fn handles_per_box(dim: usize) -> usize {
    2 * dim + if dim == 2 { 4 } else { 0 }
}

/// The faces handle `handle` moves, as `(axis, upper)`: one for a face, two for a corner.
pub fn faces(dim: usize, handle: usize) -> Vec<(usize, bool)> {
    if handle < 2 * dim {
        vec![(handle / 2, handle % 2 == 1)]
    } else {
        let corner = handle - 2 * dim;
        vec![(0, corner & 1 == 1), (1, corner & 2 == 2)]
    }
}

/// Where handle `handle` of `region` stands: the centre of its face, or its corner.
pub fn handle_position<S: Space>(region: &Region<S>, handle: usize) -> S::Vector {
    let mut p = (region.min + region.max) * 0.5;
    for (axis, upper) in faces(S::DIM, handle) {
        p[axis] = if upper { region.max[axis] } else { region.min[axis] };
    }
    p
}

/// `region` with the faces of `handle` moved to `point` (only the moved axes of `point` count).
/// A face dragged past the opposite one stops there: the box keeps a size of at least 0.
pub fn drag<S: Space>(region: &Region<S>, handle: usize, point: S::Vector) -> Region<S> {
    let mut out = *region;
    for (axis, upper) in faces(S::DIM, handle) {
        let v = point[axis];
        if !v.is_finite() {
            continue;
        }
        if upper {
            out.max[axis] = v.max(region.min[axis]);
        } else {
            out.min[axis] = v.min(region.max[axis]);
        }
    }
    out
}

/// A short name for handle `handle` in `dim` dimensions, for the editor's tooltip.
pub fn handle_name(dim: usize, handle: usize) -> String {
    const AXES: [&str; 3] = ["x", "y", "z"];
    faces(dim, handle)
        .iter()
        .map(|&(axis, upper)| format!("{}{}", if upper { "+" } else { "-" }, AXES[axis]))
        .collect::<Vec<_>>()
        .join(" ")
}

/// What a handle id names: the box it belongs to and its handle on that box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct HandleId {
    /// The box: `None` for the tank's bounds, `Some(i)` for the spawner's region `i`.
    pub region: Option<usize>,
    /// The handle on that box.
    pub handle: usize,
}

impl HandleId {
    /// The id as one number (the bounds' handles first, then each region's).
    pub fn encode(self, dim: usize) -> i32 {
        let owner = self.region.map_or(0, |r| r + 1);
        (owner * handles_per_box(dim) + self.handle) as i32
    }

    /// The handle a number names, or `None` for a negative one.
    pub fn decode(id: i32, dim: usize) -> Option<Self> {
        let id = usize::try_from(id).ok()?;
        let per = handles_per_box(dim);
        Some(Self {
            region: (id / per).checked_sub(1),
            handle: id % per,
        })
    }
}

/// The label at an emitter's arrow: its rate, or `off` while it is disabled.
pub fn jet_label(rate: f64, enabled: bool) -> String {
    if enabled {
        format!("{rate} /s")
    } else {
        "off".to_owned()
    }
}

/// The emitter's arrow in its own frame, as line segments: the jet from `centre` along
/// `direction` (unit) for `length`, its head, and the nozzle across it (`across`: one axis in 2D,
/// a bar of `half_width` either side; two in 3D, a ring of that radius).
pub fn jet_arrow<S: Space>(
    centre: S::Vector,
    direction: S::Vector,
    across: &[S::Vector],
    half_width: f64,
    length: f64,
) -> Vec<(S::Vector, S::Vector)> {
    let tip = centre + direction * length;
    let head = 0.25 * length;
    let mut lines = vec![(centre, tip)];
    for &a in across {
        lines.push((tip, tip - direction * head + a * (0.5 * head)));
        lines.push((tip, tip - direction * head - a * (0.5 * head)));
    }
    match across {
        [a] => lines.push((centre - *a * half_width, centre + *a * half_width)),
        [a, b, ..] => {
            const SEGMENTS: usize = 24;
            let at = |i: usize| {
                let t = std::f64::consts::TAU * i as f64 / SEGMENTS as f64;
                centre + (*a * t.cos() + *b * t.sin()) * half_width
            };
            lines.extend((0..SEGMENTS).map(|i| (at(i), at(i + 1))));
        }
        [] => {}
    }
    lines
}

/// The distance along the line through `point` with unit direction `axis` to where it comes
/// closest to the ray from `origin` along `ray`: how far a 3D handle on that axis follows the
/// pointer. `None` when the ray runs parallel to the axis (no single closest point).
pub fn along_axis(point: DVec3, axis: DVec3, origin: DVec3, ray: DVec3) -> Option<f64> {
    // Closest points of two lines: solve for the axis parameter s and the ray parameter t.
    let w = point - origin;
    let (a, b, c) = (axis.dot(axis), axis.dot(ray), ray.dot(ray));
    let (d, e) = (axis.dot(w), ray.dot(w));
    let denominator = a * c - b * b;
    if denominator.abs() <= 1e-9 * a * c {
        return None;
    }
    Some((b * e - c * d) / denominator)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;
    use sph_core::{Space2, Space3};

    fn rect(min: (f64, f64), max: (f64, f64)) -> Region<Space2> {
        Region {
            min: DVec2::new(min.0, min.1),
            max: DVec2::new(max.0, max.1),
        }
    }

    #[test]
    fn handles_stand_on_faces_and_corners() {
        let r = rect((0.0, 0.0), (100.0, 50.0));
        let all: Vec<DVec2> = (0..handles_per_box(2)).map(|h| handle_position(&r, h)).collect();
        assert_eq!(
            all,
            [
                DVec2::new(0.0, 25.0),
                DVec2::new(100.0, 25.0),
                DVec2::new(50.0, 0.0),
                DVec2::new(50.0, 50.0),
                DVec2::new(0.0, 0.0),
                DVec2::new(100.0, 0.0),
                DVec2::new(0.0, 50.0),
                DVec2::new(100.0, 50.0),
            ]
        );
        let b = Region::<Space3> {
            min: DVec3::ZERO,
            max: DVec3::new(2.0, 4.0, 6.0),
        };
        assert_eq!(handles_per_box(3), 6);
        assert_eq!(handle_position(&b, 5), DVec3::new(1.0, 2.0, 6.0));
        assert_eq!(handle_name(3, 5), "+z");
        assert_eq!(handle_name(2, 7), "+x +y");
    }

    #[test]
    fn dragging_a_face_moves_only_that_face() {
        let r = rect((0.0, 0.0), (100.0, 50.0));
        // The right face to x = 140; the pointer's y does not matter for it.
        assert_eq!(drag(&r, 1, DVec2::new(140.0, 999.0)), rect((0.0, 0.0), (140.0, 50.0)));
        // The top-left corner moves both of its faces.
        assert_eq!(drag(&r, 4, DVec2::new(-10.0, 5.0)), rect((-10.0, 5.0), (100.0, 50.0)));
        // Past the opposite face, the box stops at a size of 0 rather than turning inside out.
        assert_eq!(drag(&r, 0, DVec2::new(300.0, 0.0)), rect((100.0, 0.0), (100.0, 50.0)));
        // A pointer off at infinity leaves the box as it was.
        assert_eq!(drag(&r, 1, DVec2::new(f64::NAN, 0.0)), r);
    }

    #[test]
    fn ids_name_the_box_and_the_handle() {
        for dim in [2, 3] {
            for region in [None, Some(0), Some(3)] {
                for handle in 0..handles_per_box(dim) {
                    let id = HandleId { region, handle };
                    assert_eq!(HandleId::decode(id.encode(dim), dim), Some(id));
                }
            }
        }
        assert_eq!(HandleId::decode(-1, 3), None);
        assert_eq!(
            HandleId {
                region: Some(0),
                handle: 2
            }
            .encode(3),
            8
        );
    }

    #[test]
    fn the_arrow_points_along_the_jet_and_spans_the_nozzle() {
        let lines = jet_arrow::<Space2>(DVec2::ZERO, DVec2::X, &[DVec2::Y], 12.0, 50.0);
        assert_eq!(lines[0], (DVec2::ZERO, DVec2::new(50.0, 0.0)));
        // The head's two strokes end behind the tip, either side of the shaft.
        assert!(lines[1..3].iter().all(|&(tip, end)| tip.x == 50.0 && end.x < 50.0));
        assert!(lines[1].1.y * lines[2].1.y < 0.0);
        assert_eq!(lines[3], (DVec2::new(0.0, -12.0), DVec2::new(0.0, 12.0)));
        // In 3D the nozzle is a closed ring of its radius.
        let ring = jet_arrow::<Space3>(DVec3::ZERO, -DVec3::Z, &[DVec3::X, DVec3::Y], 0.5, 1.0);
        let rim = &ring[5..];
        assert!(rim.iter().all(|(a, _)| (a.length() - 0.5).abs() < 1e-12 && a.z == 0.0));
        assert!((rim.last().unwrap().1 - rim[0].0).length() < 1e-12);
    }

    #[test]
    fn a_handle_follows_the_pointer_along_its_axis() {
        // A handle at the origin on x; a ray looking down -z through x = 3 meets the axis there.
        let s = along_axis(DVec3::ZERO, DVec3::X, DVec3::new(3.0, 0.0, 10.0), -DVec3::Z);
        assert!((s.unwrap() - 3.0).abs() < 1e-12);
        // A slanted ray: the closest point is where it passes over the axis.
        let ray = DVec3::new(1.0, -1.0, -1.0).normalize();
        let s = along_axis(DVec3::new(1.0, 0.0, 0.0), DVec3::X, DVec3::new(0.0, 2.0, 2.0), ray).unwrap();
        assert!((s - 1.0).abs() < 1e-9, "{s}");
        // Looking straight along the axis gives no point.
        assert_eq!(
            along_axis(DVec3::ZERO, DVec3::X, DVec3::new(-5.0, 0.0, 0.0), DVec3::X),
            None
        );
    }
}
