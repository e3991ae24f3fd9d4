//! Level geometry (tile layers, triangle meshes, height maps, grid maps) as a signed distance
//! sampled on a regular grid: baked once from the geometry, then read by the collision steps
//! as any other shape's distance, interpolated (bilinear in 2D, trilinear in 3D). Exact within
//! a band about the surface (the kernel's reach and a little more), clamped to the band beyond
//! it, which keeps it a lower bound for the sweep's sphere tracing.
//!
//! What counts as solid: a closed outline (2D) or mesh (3D), or a height field, is solid
//! inside, counted by the parity of the crossings of a ray towards +y; touching solids are one
//! union, the seams between them (an edge or face given twice) dropped. An open mesh, a
//! hollow outline, and a solid too thin for the grid to resolve become a shell of
//! `shell` about their surface, so that they still stop water.

use glam::DVec3;
use rayon::prelude::*;

use super::{Collider, Shape};
use crate::space::Space;

/// Most grid points one distance grid may have (64 MiB of f32).
pub const MAX_GRID_POINTS: u64 = 1 << 24;

/// A signed distance sampled on the points `origin + cell * (i, j, k)`, x fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct DistanceGrid<S: Space> {
    /// The first grid point, in the shape's frame.
    pub origin: S::Vector,
    /// The points' spacing (length).
    pub cell: f64,
    /// Points per axis (at least 2 on each of the dimension's axes; 1 on z in 2D).
    pub size: [u32; 3],
    /// The distances, f32 as the GPU reads them.
    pub values: Vec<f32>,
    /// Per point, what the solid adds to the density constraint's wall share beyond the plane
    /// through the nearest point ([`Self::with_shares`]); empty for none (0 everywhere). The
    /// GPU reads them after the distances.
    pub shares: Vec<f32>,
}

impl<S: Space> DistanceGrid<S> {
    /// The interpolated distance at `q` (shape frame); outside the grid, that of the nearest
    /// point of its box plus the way to it.
    pub fn distance(&self, q: S::Vector) -> f64 {
        let (distance, outside) = self.interpolate(&self.values, q);
        distance + outside
    }

    /// The interpolated share correction at `q` (shape frame; outside the grid, that of the
    /// box's nearest point): what the density constraint adds to the share of the plane
    /// through the nearest point.
    pub fn share_correction(&self, q: S::Vector) -> f64 {
        if self.shares.is_empty() {
            return 0.0;
        }
        self.interpolate(&self.shares, q).0
    }

    /// `field` (a value per point) interpolated at `q` clamped to the box, and how far `q` is
    /// from the box.
    fn interpolate(&self, field: &[f32], q: S::Vector) -> (f64, f64) {
        let mut base = [0usize; 3];
        let mut frac = [0.0f64; 3];
        let mut outside = 0.0;
        for axis in 0..S::DIM {
            let last = (self.size[axis] - 1) as f64;
            let u = (q[axis] - self.origin[axis]) / self.cell;
            let clamped = u.clamp(0.0, last);
            outside += ((u - clamped) * self.cell).powi(2);
            let i = clamped.floor().min(last - 1.0);
            base[axis] = i as usize;
            frac[axis] = clamped - i;
        }
        let (nx, ny) = (self.size[0] as usize, self.size[1] as usize);
        let mut sum = 0.0;
        for corner in 0..1usize << S::DIM {
            let mut index = 0;
            let mut weight = 1.0;
            for axis in (0..S::DIM).rev() {
                let bit = (corner >> axis) & 1;
                let stride = [1, nx, nx * ny][axis];
                index += (base[axis] + bit) * stride;
                weight *= if bit == 1 { frac[axis] } else { 1.0 - frac[axis] };
            }
            sum += weight * field[index] as f64;
        }
        (sum, outside.sqrt())
    }

    /// This grid with its share corrections set at the points of `window` (index ranges per
    /// axis) and as far about it as they read (every point: the grid's whole size). At a point
    /// within `h` of the surface, the correction is the share of a spiky² neighbourhood of
    /// support `h` that the solid takes less the share that the plane through the nearest
    /// point takes, both summed over the same samples (grid points about `h / 4` apart, each
    /// counted solid by its distance over a sample's width), so that it is 0 at a flat
    /// surface, where the plane's share is exact, and gives concave corners their second wall
    /// and convex edges their missing part (as a volume map does, Bender et al. 2019).
    pub fn with_shares(mut self, h: f64, window: &[std::ops::Range<usize>; 3]) -> Self {
        let points = self.values.len();
        if self.shares.len() != points {
            self.shares = vec![0.0; points];
        }
        let stride = ((h / (4.0 * self.cell)).floor() as usize).max(1);
        let width = stride as f64 * self.cell;
        let steps = (h / width).ceil() as i64;
        let reach = steps * stride as i64;
        let z_steps = if S::DIM == 3 { steps } else { 0 };
        let size = self.size.map(|n| n as i64);
        // The samples: each one's step in points, its index step, its kernel weight, and its
        // offset by axis (apart, so that the plane's sum runs in vector lanes).
        let (mut steps_at, mut index_steps, mut weights) = (Vec::new(), Vec::new(), Vec::new());
        let mut offsets = [Vec::new(), Vec::new(), Vec::new()];
        for k in -z_steps..=z_steps {
            for j in -steps..=steps {
                for i in -steps..=steps {
                    let offset = DVec3::new(i as f64, j as f64, k as f64) * width;
                    let r = offset.length();
                    if r < h {
                        let step = [i, j, k].map(|n| n * stride as i64);
                        let index = (step[2] * size[1] + step[1]) * size[0] + step[0];
                        steps_at.push(step);
                        index_steps.push(index);
                        weights.push((1.0 - r / h).powi(2) as f32);
                        for axis in 0..3 {
                            offsets[axis].push(offset[axis] as f32);
                        }
                    }
                }
            }
        }
        let total: f32 = weights.iter().sum();
        // The index steps from the lowest sample, so that an inner point's are plain indices.
        let lowest = -index_steps.iter().copied().min().unwrap_or(0);
        let index_steps: Vec<usize> = index_steps.iter().map(|&n| (n + lowest) as usize).collect();
        let lowest = lowest as usize;
        let grow = reach as usize + 1;
        let grown: [std::ops::Range<usize>; 3] = std::array::from_fn(|axis| {
            window[axis].start.saturating_sub(grow)..(window[axis].end + grow).min(self.size[axis] as usize)
        });
        let values = &self.values;
        let index = |p: [i64; 3]| {
            let [i, j, k] = std::array::from_fn(|axis| p[axis].clamp(0, size[axis] - 1));
            ((k * size[1] + j) * size[0] + i) as usize
        };
        let per_width = 1.0 / width as f32;
        let solid = |d: f32| (0.5 - d * per_width).clamp(0.0, 1.0);
        // Where a particle can be: outside, or inside by less than the interpolation reaches
        // from the skin.
        let (deepest, farthest) = (-2.0 * self.cell as f32, h as f32);
        let rows: Vec<(usize, Vec<f32>)> = grown[2]
            .clone()
            .flat_map(|k| grown[1].clone().map(move |j| (k, j)))
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|(k, j)| {
                let row = grown[0]
                    .clone()
                    .map(|i| {
                        let at = [i as i64, j as i64, k as i64];
                        let here = index(at);
                        let d = values[here];
                        if d <= deepest || d >= farthest {
                            return 0.0;
                        }
                        let mut normal = [0.0f32; 3];
                        for (axis, n) in normal.iter_mut().enumerate().take(S::DIM) {
                            let (mut up, mut down) = (at, at);
                            up[axis] += 1;
                            down[axis] -= 1;
                            *n = values[index(up)] - values[index(down)];
                        }
                        let Some(normal) = glam::Vec3::from_array(normal).try_normalize() else {
                            return 0.0;
                        };
                        let [ox, oy, oz] = &offsets;
                        let plane: f32 = (weights.iter().zip(ox).zip(oy).zip(oz))
                            .map(|(((w, x), y), z)| w * solid(d + normal.x * x + normal.y * y + normal.z * z))
                            .sum();
                        let inner = (0..S::DIM).all(|axis| at[axis] >= reach && at[axis] + reach < size[axis]);
                        let sum: f32 = if inner {
                            let base = &values[here - lowest..];
                            (index_steps.iter().zip(&weights))
                                .map(|(&step, w)| w * solid(base[step]))
                                .sum()
                        } else {
                            (steps_at.iter().zip(&weights))
                                .map(|(step, w)| {
                                    w * solid(values[index([at[0] + step[0], at[1] + step[1], at[2] + step[2]])])
                                })
                                .sum()
                        };
                        (sum - plane) / total
                    })
                    .collect();
                (
                    (k * self.size[1] as usize + j) * self.size[0] as usize + grown[0].start,
                    row,
                )
            })
            .collect();
        for (at, row) in rows {
            self.shares[at..at + row.len()].copy_from_slice(&row);
        }
        self
    }

    /// The largest distance from the shape's origin to the grid's box.
    pub fn bounding_radius(&self) -> f64 {
        let mut far = 0.0;
        for axis in 0..S::DIM {
            let end = self.origin[axis] + self.cell * (self.size[axis] - 1) as f64;
            far += self.origin[axis].abs().max(end.abs()).powi(2);
        }
        far.sqrt()
    }

    /// Bytes the distances and share corrections take.
    pub fn bytes(&self) -> usize {
        (self.values.len() + self.shares.len()) * 4
    }
}

/// A segment (2D, the third point equal to the second, z 0) or a triangle (3D).
type Piece = [DVec3; 3];

/// Level geometry in one frame, collected for a bake.
#[derive(Clone, Debug, Default)]
pub struct LevelGeometry<S: Space> {
    /// Groups of pieces, each closed: solid where a ray towards +y crosses it an odd number of
    /// times.
    solids: Vec<Vec<Piece>>,
    /// Pieces with a shell about them.
    shells: Vec<Piece>,
    /// Analytic solids (a grid map's box and hull items).
    shapes: Vec<Collider<S>>,
}

fn lift<S: Space>(v: S::Vector) -> DVec3 {
    DVec3::new(v[0], v[1], if S::DIM == 3 { v[2] } else { 0.0 })
}

/// A piece's measure: length (2D) or area (3D).
fn measure(p: &Piece, dim: usize) -> f64 {
    if dim == 2 {
        (p[1] - p[0]).length()
    } else {
        0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
    }
}

/// The pieces' enclosed area (2D) or volume (3D), for a closed, consistently wound group.
fn enclosed(pieces: &[Piece], dim: usize) -> f64 {
    let sum: f64 = pieces
        .iter()
        .map(|p| {
            if dim == 2 {
                0.5 * (p[0].x * p[1].y - p[1].x * p[0].y)
            } else {
                p[0].dot(p[1].cross(p[2])) / 6.0
            }
        })
        .sum();
    sum.abs()
}

/// A piece's corners in an order-free key (the seam test).
fn piece_key(p: &Piece, dim: usize) -> [[u64; 3]; 3] {
    let mut key = [[0; 3]; 3];
    for (k, v) in key.iter_mut().zip(&p[..dim]) {
        *k = v.to_array().map(f64::to_bits);
    }
    key[..dim].sort_unstable();
    key
}

/// `pieces` without those given twice (the seams of touching solids).
fn without_seams(pieces: Vec<Piece>, dim: usize) -> Vec<Piece> {
    let mut count = std::collections::HashMap::new();
    for p in &pieces {
        *count.entry(piece_key(p, dim)).or_insert(0u32) += 1;
    }
    pieces
        .into_iter()
        .filter(|p| count[&piece_key(p, dim)] % 2 == 1)
        .collect()
}

/// Whether every edge of the triangles is shared by an even number of them (a closed mesh).
fn is_closed(triangles: &[Piece]) -> bool {
    let mut count = std::collections::HashMap::new();
    for t in triangles {
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let mut edge = [t[a].to_array().map(f64::to_bits), t[b].to_array().map(f64::to_bits)];
            edge.sort_unstable();
            *count.entry(edge).or_insert(0u32) += 1;
        }
    }
    count.values().all(|c| c % 2 == 0)
}

impl<S: Space> LevelGeometry<S> {
    /// Nothing yet.
    pub fn new() -> Self {
        LevelGeometry {
            solids: Vec::new(),
            shells: Vec::new(),
            shapes: Vec::new(),
        }
    }

    /// Whether nothing was added.
    pub fn is_empty(&self) -> bool {
        self.solids.is_empty() && self.shells.is_empty() && self.shapes.is_empty()
    }

    /// Touching solid polygons (2D), such as a tile layer's, as one solid: the edges two of
    /// them share are dropped. Polygons that touch along edges make one piece of solid; a piece
    /// narrower than `thin` (twice its area over its outer perimeter) becomes a shell.
    pub fn add_polygons(&mut self, polygons: &[Vec<S::Vector>], thin: f64) {
        let outlines: Vec<Vec<Piece>> = polygons
            .iter()
            .filter(|o| o.len() >= 3)
            .map(|outline| {
                (0..outline.len())
                    .map(|i| {
                        let (a, b) = (lift::<S>(outline[i]), lift::<S>(outline[(i + 1) % outline.len()]));
                        [a, b, b]
                    })
                    .collect()
            })
            .collect();
        fn find(root: &mut [usize], k: usize) -> usize {
            let mut k = k;
            while root[k] != k {
                root[k] = root[root[k]];
                k = root[k];
            }
            k
        }
        // Each edge's first polygon and how many polygons give it; polygons sharing an edge
        // join one piece.
        let mut owners: std::collections::HashMap<[[u64; 3]; 3], (usize, u32)> =
            std::collections::HashMap::with_capacity(outlines.iter().map(Vec::len).sum());
        let mut root: Vec<usize> = (0..outlines.len()).collect();
        for (k, pieces) in outlines.iter().enumerate() {
            for p in pieces {
                let owner = owners.entry(piece_key(p, 2)).or_insert((k, 0));
                owner.1 += 1;
                if owner.0 != k {
                    let (a, b) = (find(&mut root, owner.0), find(&mut root, k));
                    root[a] = b;
                }
            }
        }
        // Per piece of solid: its area, its outer perimeter, and its outer edges.
        let mut solids: std::collections::HashMap<usize, (f64, f64, Vec<Piece>)> = std::collections::HashMap::new();
        for (k, pieces) in outlines.iter().enumerate() {
            let piece = solids.entry(find(&mut root, k)).or_default();
            piece.0 += enclosed(pieces, 2);
            for p in pieces.iter().filter(|p| owners[&piece_key(p, 2)].1 % 2 == 1) {
                piece.1 += measure(p, 2);
                piece.2.push(*p);
            }
        }
        let mut group = Vec::new();
        for (area, perimeter, edges) in solids.into_values() {
            if 2.0 * area < thin * perimeter {
                self.shells.extend(edges);
            } else {
                group.extend(edges);
            }
        }
        if !group.is_empty() {
            self.solids.push(group);
        }
    }

    /// Hollow segments (2D, pairs of end points), as a shell.
    pub fn add_segments(&mut self, points: &[S::Vector]) {
        self.shells.extend(points.chunks_exact(2).map(|ab| {
            let (a, b) = (lift::<S>(ab[0]), lift::<S>(ab[1]));
            [a, b, b]
        }));
    }

    /// A triangle mesh (3D): solid inside when closed and thicker than `thin` (three times
    /// its volume over its area), else a shell.
    pub fn add_mesh(&mut self, triangles: &[[S::Vector; 3]], thin: f64) {
        let pieces: Vec<Piece> = triangles.iter().map(|t| t.map(lift::<S>)).collect();
        let area: f64 = pieces.iter().map(|p| measure(p, 3)).sum();
        if is_closed(&pieces) && 3.0 * enclosed(&pieces, 3) >= thin * area {
            self.solids.push(without_seams(pieces, 3));
        } else {
            self.shells.extend(pieces);
        }
    }

    /// A height field's surface (3D): solid below it.
    pub fn add_height_field(&mut self, triangles: &[[S::Vector; 3]]) {
        self.solids.push(triangles.iter().map(|t| t.map(lift::<S>)).collect());
    }

    /// An analytic solid, placed.
    pub fn add_shape(&mut self, shape: Shape<S>, centre: S::Vector, rotation: super::Rotation) {
        self.shapes.push(Collider::fixed(shape, centre, rotation));
    }

    /// `other`'s geometry, in the same frame.
    pub fn add(&mut self, other: &Self) {
        self.solids.extend(other.solids.iter().cloned());
        self.shells.extend_from_slice(&other.shells);
        self.shapes.extend(other.shapes.iter().cloned());
    }

    /// `other`'s geometry turned by `rotation` and moved by `centre` (its frame's place in this
    /// one): how sources in frames of their own join one level.
    pub fn add_placed(&mut self, other: &Self, centre: S::Vector, rotation: super::Rotation) {
        let (centre, lifted) = (centre, lift::<S>(centre));
        let place = |v: DVec3| {
            let mut p = S::splat(0.0);
            for axis in 0..S::DIM {
                p[axis] = v[axis];
            }
            lift::<S>(super::shapes::rotate::<S>(&rotation, p, false)) + lifted
        };
        let piece = |p: &Piece| p.map(place);
        self.solids
            .extend(other.solids.iter().map(|g| g.iter().map(piece).collect::<Vec<_>>()));
        self.shells.extend(other.shells.iter().map(piece));
        self.shapes.extend(other.shapes.iter().map(|c| {
            Collider::fixed(
                c.shape.clone(),
                super::shapes::rotate::<S>(&rotation, c.centre, false) + centre,
                super::shapes::compose::<S>(&rotation, &c.rotation),
            )
        }));
    }

    /// The box around everything added (`None` when nothing was), analytic shapes by their
    /// bounding spheres.
    pub fn bounds(&self) -> Option<(S::Vector, S::Vector)> {
        let mut lo = S::splat(f64::INFINITY);
        let mut hi = S::splat(f64::NEG_INFINITY);
        let mut grow = |p: DVec3, r: f64| {
            for axis in 0..S::DIM {
                lo[axis] = lo[axis].min(p[axis] - r);
                hi[axis] = hi[axis].max(p[axis] + r);
            }
        };
        for p in self.solids.iter().flatten().chain(&self.shells) {
            p.iter().for_each(|&v| grow(v, 0.0));
        }
        for c in &self.shapes {
            grow(lift::<S>(c.centre), c.shape.bounding_radius());
        }
        (lo[0] <= hi[0]).then_some((lo, hi))
    }

    /// Pieces and shapes in all.
    pub fn piece_count(&self) -> usize {
        self.solids.iter().map(Vec::len).sum::<usize>() + self.shells.len() + self.shapes.len()
    }

    /// The grid of points `cell` apart over `region` (`(min, max)`, grown to whole cells): the
    /// signed distance, exact within `band` of the surface and clamped to `band` beyond it;
    /// shells `shell` thick on each side. An error names the points it would take when they
    /// pass [`MAX_GRID_POINTS`].
    pub fn bake(
        &self,
        region: (S::Vector, S::Vector),
        cell: f64,
        band: f64,
        shell: f64,
    ) -> Result<DistanceGrid<S>, String> {
        let mut size = [1u32; 3];
        let mut points = 1u64;
        for (axis, n) in size.iter_mut().enumerate().take(S::DIM) {
            let extent = (region.1[axis] - region.0[axis]).max(0.0);
            let count = ((extent / cell).ceil() as u64 + 1).max(2);
            points = points.saturating_mul(count);
            *n = count.min(u32::MAX as u64) as u32;
        }
        if points > MAX_GRID_POINTS || !cell.is_finite() || cell <= 0.0 {
            return Err(format!(
                "a distance grid of {points} points ({} MiB) with cells of {cell}, more than the \
                 {MAX_GRID_POINTS} points it may have",
                (points * 4) >> 20
            ));
        }
        let window = size.map(|n| 0..n as usize);
        Ok(DistanceGrid {
            origin: region.0,
            cell,
            size,
            values: self.values(region.0, cell, size, &window, band, shell),
            shares: Vec::new(),
        })
    }

    /// The points of `grid` (this geometry's bake as it was before it became `self` from
    /// `old`) whose values may differ from a new bake's, as index ranges per axis: the columns
    /// of points along y that come within `reach` (the band and the shell) of a piece that
    /// differs between the two. A column no changed piece crosses keeps its parity, and a point
    /// farther than that from every changed piece keeps its distance; an analytic shape that
    /// differs counts within its bounding sphere and `reach`. Solid groups found unchanged in
    /// both are set aside, the others compared in order, and a group without a partner changed
    /// whole (a source added to or taken from a merged level). Empty ranges when nothing
    /// changed.
    pub fn changed_points(&self, old: &Self, grid: &DistanceGrid<S>, reach: f64) -> [std::ops::Range<usize>; 3] {
        let mut changed: Vec<Piece> = changed_pieces(&self.shells, &old.shells);
        let (new, was) = (
            unmatched(&self.solids, &old.solids),
            unmatched(&old.solids, &self.solids),
        );
        for k in 0..new.len().max(was.len()) {
            let (a, b) = (new.get(k).map_or(&[][..], |g| g), was.get(k).map_or(&[][..], |g| g));
            changed.extend(changed_pieces(a, b));
        }
        // The boxes the changes reach: a piece's grown by `reach`; an analytic shape, which
        // the bake stamps within its bounding sphere and the band, by as much and `reach`.
        let mut boxes: Vec<(DVec3, DVec3)> = changed
            .iter()
            .map(|p| (p[0].min(p[1]).min(p[2]) - reach, p[0].max(p[1]).max(p[2]) + reach))
            .collect();
        boxes.extend(changed_shapes(&self.shapes, &old.shapes).map(|c| {
            let r = DVec3::splat(c.shape.bounding_radius() + reach);
            (lift::<S>(c.centre) - r, lift::<S>(c.centre) + r)
        }));
        let mut window = grid.size.map(|n| 0..n as usize);
        if boxes.is_empty() {
            window[0] = 0..0;
            return window;
        }
        let axes: &[usize] = if S::DIM == 3 { &[0, 2] } else { &[0] };
        for &axis in axes {
            let lo = boxes.iter().map(|b| b.0[axis]).fold(f64::INFINITY, f64::min);
            let hi = boxes.iter().map(|b| b.1[axis]).fold(f64::NEG_INFINITY, f64::max);
            let n = grid.size[axis] as f64;
            let first = ((lo - grid.origin[axis]) / grid.cell).floor().clamp(0.0, n);
            let last = ((hi - grid.origin[axis]) / grid.cell).ceil().clamp(0.0, n - 1.0);
            window[axis] = first as usize..(last as usize + 1).max(first as usize);
        }
        window
    }

    /// `grid` with the points of `window` (index ranges per axis) baked again from this
    /// geometry: bit for bit a whole new bake where `window` holds what
    /// [`Self::changed_points`] gives.
    pub fn rebake(
        &self,
        grid: &DistanceGrid<S>,
        window: &[std::ops::Range<usize>; 3],
        band: f64,
        shell: f64,
    ) -> DistanceGrid<S> {
        let mut values = grid.values.clone();
        let width = window[0].len();
        if width > 0 {
            let part = self.values(grid.origin, grid.cell, grid.size, window, band, shell);
            let [nx, ny, _] = grid.size.map(|n| n as usize);
            let mut rows = part.chunks_exact(width);
            for k in window[2].clone() {
                for j in window[1].clone() {
                    let at = (k * ny + j) * nx + window[0].start;
                    if let Some(row) = rows.next() {
                        values[at..at + width].copy_from_slice(row);
                    }
                }
            }
        }
        DistanceGrid { values, ..grid.clone() }
    }

    /// The bake's values at the points of `window` (index ranges per axis, x fastest) of the
    /// grid from `origin`, `cell` apart, `size` points per axis.
    fn values(
        &self,
        origin: S::Vector,
        cell: f64,
        size: [u32; 3],
        window: &[std::ops::Range<usize>; 3],
        band: f64,
        shell: f64,
    ) -> Vec<f32> {
        let [wx, wy, wz] = window.clone().map(|w| w.len());
        let at = |i: usize, j: usize, k: usize| {
            let mut p = DVec3::new(i as f64, j as f64, k as f64) * cell;
            p += lift::<S>(origin);
            p
        };
        // The index range of the window's points within `reach` of the box `lo`-`hi`.
        let range = |lo: DVec3, hi: DVec3, reach: f64, axis: usize| {
            if axis >= S::DIM {
                return 0..1;
            }
            let (start, end) = (window[axis].start as f64, window[axis].end as f64);
            let first = ((lo[axis] - reach - origin[axis]) / cell).ceil().clamp(start, end);
            let last = ((hi[axis] + reach - origin[axis]) / cell)
                .floor()
                .clamp(start - 1.0, end - 1.0);
            first as usize..(last + 1.0).max(first) as usize
        };
        // A point's slot in the window.
        let index = |i: usize, j: usize, k: usize| {
            ((k - window[2].start) * wy + (j - window[1].start)) * wx + (i - window[0].start)
        };
        // Each piece's distance, less `offset`, into the points within `reach` of it: the rows
        // (2D) or layers (3D) of points in parallel, each taking the pieces that reach it (a
        // minimum, so the order does not change the result).
        // A piece is skipped at a point that already has a distance no farther than the
        // piece's bounding sphere: most of a fine mesh's pieces, once its nearest are in.
        let visit = |pieces: Vec<&Piece>, reach: f64, offset: f64| {
            let mut out = vec![band; wx * wy * wz];
            let (axis, slab) = if S::DIM == 3 { (2, wx * wy) } else { (1, wx) };
            let spheres: Vec<(DVec3, f64)> = pieces
                .iter()
                .map(|p| {
                    let centre = (p[0] + p[1] + p[2]) / 3.0;
                    (centre, p.iter().map(|v| (*v - centre).length()).fold(0.0, f64::max))
                })
                .collect();
            out.par_chunks_mut(slab.max(1)).enumerate().for_each(|(c, points)| {
                let c = c + window[axis].start;
                for (p, &(centre, radius)) in pieces.iter().zip(&spheres) {
                    let lo = p[0].min(p[1]).min(p[2]);
                    let hi = p[0].max(p[1]).max(p[2]);
                    if !range(lo, hi, reach, axis).contains(&c) {
                        continue;
                    }
                    let rows = if S::DIM == 3 { range(lo, hi, reach, 1) } else { c..c + 1 };
                    for j in rows {
                        for i in range(lo, hi, reach, 0) {
                            let (point, at_point) = if S::DIM == 3 {
                                ((j - window[1].start) * wx + i - window[0].start, at(i, j, c))
                            } else {
                                (i - window[0].start, at(i, c, 0))
                            };
                            if (at_point - centre).length() - radius - offset >= points[point] {
                                continue;
                            }
                            let d = piece_distance(p, at_point, S::DIM) - offset;
                            points[point] = points[point].min(d);
                        }
                    }
                }
            });
            out
        };
        let unsigned = visit(self.solids.iter().flatten().collect(), band, 0.0);
        let shelled = visit(self.shells.iter().collect(), band + shell, shell);
        let mut inside = vec![false; wx * wy * wz];
        for group in &self.solids {
            mark_inside::<S>(group, size, window, &at, &index, &mut inside);
        }
        let mut values: Vec<f64> = (0..unsigned.len())
            .map(|n| {
                let d = if inside[n] { -unsigned[n] } else { unsigned[n] };
                d.min(shelled[n])
            })
            .collect();
        for c in &self.shapes {
            let reach = c.shape.bounding_radius() + band;
            let centre = lift::<S>(c.centre);
            for k in range(centre, centre, reach, 2) {
                for j in range(centre, centre, reach, 1) {
                    for i in range(centre, centre, reach, 0) {
                        let p = at(i, j, k);
                        let mut q = S::splat(0.0);
                        for axis in 0..S::DIM {
                            q[axis] = p[axis];
                        }
                        let slot = &mut values[index(i, j, k)];
                        *slot = slot.min(c.distance(q));
                    }
                }
            }
        }
        values.into_iter().map(|d| d.clamp(-band, band) as f32).collect()
    }
}

/// The analytic shapes of `a` not in `b` and of `b` not in `a` (compared by their exact
/// values, as `{:?}` writes each f64 so that it reads back the same).
fn changed_shapes<'a, S: Space>(a: &'a [Collider<S>], b: &'a [Collider<S>]) -> impl Iterator<Item = &'a Collider<S>> {
    let keys = |shapes: &[Collider<S>]| -> std::collections::HashSet<String> {
        shapes.iter().map(|c| format!("{c:?}")).collect()
    };
    let (ka, kb) = (keys(a), keys(b));
    let only_a = a.iter().filter(move |c| !kb.contains(&format!("{c:?}")));
    let only_b = b.iter().filter(move |c| !ka.contains(&format!("{c:?}")));
    only_a.chain(only_b)
}

/// The solid groups of `a` with no identical group in `b` (each of `b`'s matching one), in
/// their order.
fn unmatched<'a>(a: &'a [Vec<Piece>], b: &[Vec<Piece>]) -> Vec<&'a Vec<Piece>> {
    let key =
        |g: &[Piece]| -> Vec<[[u64; 3]; 3]> { g.iter().map(|p| p.map(|v| v.to_array().map(f64::to_bits))).collect() };
    let mut left: std::collections::HashMap<_, u32> = std::collections::HashMap::new();
    for g in b {
        *left.entry(key(g)).or_insert(0) += 1;
    }
    a.iter()
        .filter(|g| match left.get_mut(&key(g)) {
            Some(n) if *n > 0 => {
                *n -= 1;
                false
            }
            _ => true,
        })
        .collect()
}

/// The pieces of `a` not in `b` and of `b` not in `a`.
fn changed_pieces(a: &[Piece], b: &[Piece]) -> Vec<Piece> {
    let keys = |pieces: &[Piece]| -> std::collections::HashSet<[[u64; 3]; 3]> {
        pieces
            .iter()
            .map(|p| p.map(|v| v.to_array().map(f64::to_bits)))
            .collect()
    };
    let (ka, kb) = (keys(a), keys(b));
    let only = |pieces: &[Piece], other: &std::collections::HashSet<[[u64; 3]; 3]>| -> Vec<Piece> {
        pieces
            .iter()
            .filter(|p| !other.contains(&p.map(|v| v.to_array().map(f64::to_bits))))
            .copied()
            .collect()
    };
    let mut out = only(a, &kb);
    out.extend(only(b, &ka));
    out
}

/// Marks the points inside the closed group `pieces`: per column of points along y, the
/// crossings of the pieces with the column's line, and a point is inside where an odd number
/// of them lie above it. The column's line is moved off the grid by a hair, so that it does not
/// pass through the edges of geometry laid out on the grid.
fn mark_inside<S: Space>(
    pieces: &[Piece],
    size: [u32; 3],
    window: &[std::ops::Range<usize>; 3],
    at: &impl Fn(usize, usize, usize) -> DVec3,
    index: &impl Fn(usize, usize, usize) -> usize,
    inside: &mut [bool],
) {
    let nx = size[0] as usize;
    let origin = at(0, 0, 0);
    let cell = if nx > 1 { at(1, 0, 0).x - origin.x } else { 1.0 };
    let hair = DVec3::new(0.713_573, 0.0, if S::DIM == 3 { 0.294_713 } else { 0.0 }) * (cell * 1e-6);
    let (wx, wz) = (window[0].len(), window[2].len());
    let column_of = |i: usize, k: usize| (k - window[2].start) * wx + (i - window[0].start);
    let mut crossings: Vec<Vec<f64>> = vec![Vec::new(); wx * wz];
    for p in pieces {
        let lo = p[0].min(p[1]).min(p[2]);
        let hi = p[0].max(p[1]).max(p[2]);
        let columns = |axis: usize| {
            let w = &window[axis];
            let first = ((lo[axis] - origin[axis]) / cell).floor().max(w.start as f64) as usize;
            let last = (((hi[axis] - origin[axis]) / cell).ceil().max(0.0) as usize).min(w.end - 1);
            first..last + 1
        };
        let ks = if S::DIM == 3 { columns(2) } else { 0..1 };
        for k in ks {
            for i in columns(0) {
                let line = at(i, 0, k) + hair;
                if let Some(y) = crossing(p, line, S::DIM) {
                    crossings[column_of(i, k)].push(y);
                }
            }
        }
    }
    for k in window[2].clone() {
        for i in window[0].clone() {
            let column = &mut crossings[column_of(i, k)];
            if column.is_empty() {
                continue;
            }
            column.sort_unstable_by(f64::total_cmp);
            let mut above = column.len();
            let mut next = 0;
            for j in window[1].clone() {
                let y = at(i, j, k).y;
                while next < column.len() && column[next] <= y {
                    next += 1;
                    above -= 1;
                }
                if above % 2 == 1 {
                    inside[index(i, j, k)] = true;
                }
            }
        }
    }
}

/// Where the vertical line through `line` (its x, and z in 3D) crosses the piece, as y.
fn crossing(p: &Piece, line: DVec3, dim: usize) -> Option<f64> {
    if dim == 2 {
        let (a, b) = (p[0], p[1]);
        if (a.x <= line.x) == (b.x <= line.x) {
            return None;
        }
        return Some(a.y + (line.x - a.x) * (b.y - a.y) / (b.x - a.x));
    }
    // Barycentric coordinates of the line's (x, z) in the triangle's projection on xz.
    let (a, b, c) = (p[0], p[1], p[2]);
    let det = (b.x - a.x) * (c.z - a.z) - (c.x - a.x) * (b.z - a.z);
    if det == 0.0 {
        return None;
    }
    let u = ((line.x - a.x) * (c.z - a.z) - (c.x - a.x) * (line.z - a.z)) / det;
    let v = ((b.x - a.x) * (line.z - a.z) - (line.x - a.x) * (b.z - a.z)) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0).then_some(a.y + u * (b.y - a.y) + v * (c.y - a.y))
}

/// Distance from `q` to the piece.
fn piece_distance(p: &Piece, q: DVec3, dim: usize) -> f64 {
    if dim == 2 {
        return segment_distance(p[0], p[1], q);
    }
    (closest_on_triangle(p, q) - q).length()
}

fn segment_distance(a: DVec3, b: DVec3, q: DVec3) -> f64 {
    let ab = b - a;
    let t = ((q - a).dot(ab) / ab.dot(ab).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0);
    (a + ab * t - q).length()
}

/// The triangle's point nearest `q`, by its Voronoi regions.
fn closest_on_triangle(t: &Piece, q: DVec3) -> DVec3 {
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, ac, aq) = (b - a, c - a, q - a);
    let (d1, d2) = (ab.dot(aq), ac.dot(aq));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bq = q - b;
    let (d3, d4) = (ab.dot(bq), ac.dot(bq));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cq = q - c;
    let (d5, d6) = (ab.dot(cq), ac.dot(cq));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() < f64::MIN_POSITIVE {
        // A degenerate triangle: its longest edge.
        return [(a, b), (b, c), (c, a)]
            .into_iter()
            .map(|(s, e)| {
                let se = e - s;
                s + se * ((q - s).dot(se) / se.dot(se).max(f64::MIN_POSITIVE)).clamp(0.0, 1.0)
            })
            .min_by(|x, y| (*x - q).length_squared().total_cmp(&(*y - q).length_squared()))
            .unwrap_or(a);
    }
    a + ab * (vb / denom) + ac * (vc / denom)
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::space::{Space2, Space3};
    use glam::DVec2;

    fn square(x: f64, y: f64, side: f64) -> Vec<DVec2> {
        vec![
            DVec2::new(x, y),
            DVec2::new(x + side, y),
            DVec2::new(x + side, y + side),
            DVec2::new(x, y + side),
        ]
    }

    /// A row of touching tiles is one solid: the distance above it is the height, inside it
    /// the depth below the top (the seams are gone), and the grid interpolates between points.
    #[test]
    fn a_row_of_tiles_is_one_solid() {
        let mut level = LevelGeometry::<Space2>::new();
        let tiles: Vec<Vec<DVec2>> = (0..8).map(|i| square(i as f64 * 16.0, 64.0, 16.0)).collect();
        level.add_polygons(&tiles, 2.0);
        let grid = level
            .bake((DVec2::new(-16.0, 0.0), DVec2::new(144.0, 96.0)), 2.0, 12.0, 4.0)
            .unwrap();
        for x in [8.0, 16.0, 33.0, 100.0] {
            assert!((grid.distance(DVec2::new(x, 60.0)) - 4.0).abs() < 1e-5, "above at {x}");
            // The seam at x = 16 is gone: 3 below the top is -3, not the seam's -0.
            assert!((grid.distance(DVec2::new(x, 67.0)) + 3.0).abs() < 1e-5, "inside at {x}");
        }
        assert!(
            (grid.distance(DVec2::new(60.0, 20.0)) - 12.0).abs() < 1e-6,
            "clamped to the band"
        );
        assert!(
            (grid.distance(DVec2::new(-20.0, 60.0)) - 16.0).abs() < 1e-5,
            "outside the grid"
        );
    }

    /// A row of tiles 3 units high is solid for a `thin` of 2.5 (the row is one piece, 2.86 by
    /// twice its area over its perimeter), though each tile alone (6 by 3: 2) would be a shell.
    #[test]
    fn a_row_of_low_tiles_is_one_piece() {
        let mut level = LevelGeometry::<Space2>::new();
        let tiles: Vec<Vec<DVec2>> = (0..10)
            .map(|i| {
                let x = i as f64 * 6.0;
                vec![
                    DVec2::new(x, 20.0),
                    DVec2::new(x + 6.0, 20.0),
                    DVec2::new(x + 6.0, 23.0),
                    DVec2::new(x, 23.0),
                ]
            })
            .collect();
        level.add_polygons(&tiles, 2.5);
        let grid = level
            .bake((DVec2::new(0.0, 0.0), DVec2::new(60.0, 40.0)), 1.0, 8.0, 2.0)
            .unwrap();
        assert!(
            (grid.distance(DVec2::new(30.5, 18.0)) - 2.0).abs() < 1e-5,
            "the top is the row's own"
        );
        let mut alone = LevelGeometry::<Space2>::new();
        alone.add_polygons(&tiles[..1], 2.5);
        let grid = alone
            .bake((DVec2::new(0.0, 0.0), DVec2::new(60.0, 40.0)), 1.0, 8.0, 2.0)
            .unwrap();
        assert!(
            (grid.distance(DVec2::new(3.0, 18.0)) - 0.0).abs() < 1e-5,
            "alone, a shell 2 thick"
        );
    }

    /// A tile layer edited (a tile dug out, one added on top, one dug out at the edge) and an
    /// analytic ball added, each baked again only where it changed: the same grid, bit for bit,
    /// as a whole new bake, in fewer than half its points. Another solid group needs a whole
    /// bake.
    #[test]
    fn an_edited_tile_layer_is_baked_again_where_it_changed() {
        let tiles = |skip: Option<usize>, extra: bool| {
            let mut out: Vec<Vec<DVec2>> = (0..24)
                .filter(|&i| Some(i) != skip)
                .map(|i| square((i % 12) as f64 * 16.0, 64.0 + (i / 12) as f64 * 16.0, 16.0))
                .collect();
            if extra {
                out.push(square(80.0, 48.0, 16.0));
            }
            out
        };
        let region = (DVec2::new(-16.0, 0.0), DVec2::new(208.0, 112.0));
        let level = |polygons: Vec<Vec<DVec2>>| {
            let mut l = LevelGeometry::<Space2>::new();
            l.add_polygons(&polygons, 2.0);
            l.add_segments(&[DVec2::new(0.0, 20.0), DVec2::new(30.0, 20.0)]);
            l
        };
        let before = level(tiles(None, false));
        let grid = before.bake(region, 2.0, 12.0, 4.0).unwrap();
        for (what, after) in [
            ("a tile dug out", level(tiles(Some(17), false))),
            ("a tile added on top", level(tiles(None, true))),
            ("an edge tile dug out", level(tiles(Some(0), false))),
        ] {
            let whole = after.bake(region, 2.0, 12.0, 4.0).unwrap();
            let window = after.changed_points(&before, &grid, 16.0);
            let points: usize = window.iter().map(|w| w.len()).product();
            assert!(points < whole.values.len() / 2, "{what}: {points} points baked again");
            assert_ne!(whole, grid, "{what}: the edit changes the grid");
            assert_eq!(
                after.rebake(&grid, &window, 12.0, 4.0),
                whole,
                "{what}: as a whole bake"
            );
        }
        let window = before.changed_points(&before, &grid, 16.0);
        assert_eq!(window[0].len(), 0, "no change, no points");
        assert_eq!(before.rebake(&grid, &window, 12.0, 4.0), grid);
        let mut shaped = level(tiles(None, false));
        shaped.add_shape(
            Shape::Ball { radius: 4.0 },
            DVec2::new(100.0, 30.0),
            [1.0, 0.0, 0.0, 0.0],
        );
        let whole = shaped.bake(region, 2.0, 12.0, 4.0).unwrap();
        let window = shaped.changed_points(&before, &grid, 16.0);
        let points: usize = window.iter().map(|w| w.len()).product();
        assert!(
            points < whole.values.len() / 2,
            "a new ball: {points} points baked again"
        );
        assert_eq!(
            shaped.rebake(&grid, &window, 12.0, 4.0),
            whole,
            "a new ball: as a whole bake"
        );
        // Another solid group ahead of the layer's (a source merged in before it), then taken
        // out again: only its columns are baked again.
        let mut grouped = LevelGeometry::<Space2>::new();
        grouped.add_polygons(&[square(150.0, 20.0, 16.0)], 2.0);
        grouped.add_placed(&before, DVec2::ZERO, [1.0, 0.0, 0.0, 0.0]);
        let whole = grouped.bake(region, 2.0, 12.0, 4.0).unwrap();
        for (what, after, from, base, expected) in [
            ("a group added", &grouped, &before, &grid, &whole),
            ("a group taken out", &before, &grouped, &whole, &grid),
        ] {
            let window = after.changed_points(from, base, 16.0);
            let points: usize = window.iter().map(|w| w.len()).product();
            assert!(points < whole.values.len() / 4, "{what}: {points} points baked again");
            assert_eq!(
                &after.rebake(base, &window, 12.0, 4.0),
                expected,
                "{what}: as a whole bake"
            );
        }
    }

    /// Geometry placed into another frame bakes as the same geometry built there: a turned and
    /// moved tile row and ball, against the row's corners and the ball's centre turned by hand.
    #[test]
    fn placed_geometry_is_the_geometry_moved() {
        let turn = [0.6f64, 0.8, 0.0, 0.0];
        let centre = DVec2::new(30.0, -12.0);
        let moved = |p: DVec2| DVec2::new(turn[0] * p.x - turn[1] * p.y, turn[1] * p.x + turn[0] * p.y) + centre;
        let tiles: Vec<Vec<DVec2>> = (0..6).map(|i| square(i as f64 * 16.0, 40.0, 16.0)).collect();
        let mut local = LevelGeometry::<Space2>::new();
        local.add_polygons(&tiles, 2.0);
        local.add_shape(
            Shape::Ball { radius: 5.0 },
            DVec2::new(20.0, 10.0),
            [0.0, 1.0, 0.0, 0.0],
        );
        let mut placed = LevelGeometry::<Space2>::new();
        placed.add_placed(&local, centre, turn);
        let mut by_hand = LevelGeometry::<Space2>::new();
        by_hand.add_polygons(
            &tiles
                .iter()
                .map(|t| t.iter().map(|&p| moved(p)).collect())
                .collect::<Vec<_>>(),
            2.0,
        );
        by_hand.add_shape(
            Shape::Ball { radius: 5.0 },
            moved(DVec2::new(20.0, 10.0)),
            [-0.8, 0.6, 0.0, 0.0],
        );
        let region = (DVec2::new(-80.0, -20.0), DVec2::new(60.0, 120.0));
        let (a, b) = (
            placed.bake(region, 2.0, 12.0, 4.0).unwrap(),
            by_hand.bake(region, 2.0, 12.0, 4.0).unwrap(),
        );
        let worst = a
            .values
            .iter()
            .zip(&b.values)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "{worst}");
        assert!(
            a.values.iter().any(|&d| d < -3.0),
            "the tiles are solid where they went"
        );
        // In 3D: a box turned a quarter about y and moved.
        let quarter = [
            0.0,
            std::f64::consts::FRAC_1_SQRT_2,
            0.0,
            std::f64::consts::FRAC_1_SQRT_2,
        ];
        let mut local = LevelGeometry::<Space3>::new();
        local.add_mesh(&cube(DVec3::new(0.0, 0.0, 0.0), DVec3::new(0.4, 0.2, 0.1)), 0.05);
        let mut placed = LevelGeometry::<Space3>::new();
        placed.add_placed(&local, DVec3::new(0.5, 0.1, 0.5), quarter);
        let grid = placed.bake((DVec3::ZERO, DVec3::ONE), 0.02, 0.06, 0.02).unwrap();
        // The box's x now runs along -z: from (0.5, ., 0.1) to (0.6, ., 0.5).
        let d = grid.distance(DVec3::new(0.55, 0.2, 0.3));
        assert!(d < -0.035, "{d}");
        assert!((grid.distance(DVec3::new(0.55, 0.2, 0.05)) - 0.05).abs() < 0.01);
    }

    /// A tile one unit thick is too thin for cells of 2: it becomes a shell that the grid
    /// points see, so that its distance goes below 0 at its line.
    #[test]
    fn a_thin_tile_becomes_a_shell() {
        let mut level = LevelGeometry::<Space2>::new();
        level.add_polygons(
            &[vec![
                DVec2::new(0.0, 10.0),
                DVec2::new(40.0, 10.0),
                DVec2::new(40.0, 11.0),
                DVec2::new(0.0, 11.0),
            ]],
            4.0,
        );
        let grid = level
            .bake((DVec2::new(0.0, 0.0), DVec2::new(40.0, 20.0)), 2.0, 8.0, 3.0)
            .unwrap();
        assert!(grid.distance(DVec2::new(20.0, 10.5)) < -2.0);
        assert!((grid.distance(DVec2::new(20.0, 4.0)) - 3.0).abs() < 0.1);
    }

    /// The twelve triangles of the box `lo`-`hi`, wound outwards.
    pub(in crate::collider) fn cube(lo: DVec3, hi: DVec3) -> Vec<[DVec3; 3]> {
        let corner = |k: usize| DVec3::new([lo.x, hi.x][k & 1], [lo.y, hi.y][(k >> 1) & 1], [lo.z, hi.z][k >> 2]);
        // Each face as two triangles, wound outwards.
        let faces = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        faces
            .iter()
            .flat_map(|f| [[f[0], f[1], f[2]], [f[0], f[2], f[3]]])
            .map(|t| t.map(corner))
            .collect()
    }

    /// A height field with one vertex raised, beside a closed box that stays, baked again only
    /// near the vertex: bit for bit the whole bake, in fewer than half its points, share
    /// corrections included.
    #[test]
    fn an_edited_height_field_is_baked_again_where_it_changed() {
        let surface = |raised: f64| {
            let at = |i: usize, j: usize| {
                let bump = if (i, j) == (4, 5) { raised } else { 0.0 };
                DVec3::new(i as f64 * 0.1, 0.2 + 0.02 * (i as f64).sin() + bump, j as f64 * 0.1)
            };
            let mut triangles = Vec::new();
            for i in 0..10 {
                for j in 0..10 {
                    triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                    triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
                }
            }
            let mut level = LevelGeometry::<Space3>::new();
            level.add_height_field(&triangles);
            level.add_mesh(&cube(DVec3::new(0.7, 0.25, 0.7), DVec3::new(0.9, 0.45, 0.9)), 0.05);
            level
        };
        let region = (DVec3::ZERO, DVec3::new(1.0, 0.6, 1.0));
        let before = surface(0.0);
        let grid = before.bake(region, 0.02, 0.06, 0.02).unwrap();
        let after = surface(0.05);
        let whole = after.bake(region, 0.02, 0.06, 0.02).unwrap();
        let window = after.changed_points(&before, &grid, 0.08);
        let points: usize = window.iter().map(|w| w.len()).product();
        assert!(
            points < whole.values.len() / 2,
            "{points} of {} points",
            whole.values.len()
        );
        assert_ne!(whole, grid, "the edit changes the grid");
        assert_eq!(after.rebake(&grid, &window, 0.06, 0.02), whole, "as a whole bake");
        // The share corrections too, set again about the window (h 0.04: the band less two
        // cells).
        let all = grid.size.map(|n| 0..n as usize);
        let (grid, whole) = (grid.with_shares(0.04, &all), whole.with_shares(0.04, &all));
        let rebaked = after.rebake(&grid, &window, 0.06, 0.02).with_shares(0.04, &window);
        assert!(rebaked.shares != grid.shares, "the edit changes the share corrections");
        assert_eq!(rebaked, whole, "share corrections as a whole bake's");
    }

    /// A closed box mesh: negative inside by the crossings, the distance to its faces outside;
    /// an open plane gets a shell; a height field is solid below.
    #[test]
    fn meshes_and_height_fields() {
        let mut level = LevelGeometry::<Space3>::new();
        level.add_mesh(&cube(DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.5, 1.0)), 0.2);
        let grid = level
            .bake((DVec3::splat(-0.5), DVec3::splat(1.5)), 0.05, 0.3, 0.05)
            .unwrap();
        assert!((grid.distance(DVec3::new(0.5, 0.6, 0.5)) - 0.1).abs() < 1e-5);
        assert!((grid.distance(DVec3::new(0.5, 0.4, 0.5)) + 0.1).abs() < 1e-5);
        assert!((grid.distance(DVec3::new(0.5, 0.25, 0.5)) + 0.25).abs() < 1e-5);
        let mut open = LevelGeometry::<Space3>::new();
        open.add_mesh(&cube(DVec3::ZERO, DVec3::new(1.0, 0.5, 1.0))[4..6], 0.2);
        let grid = open
            .bake((DVec3::splat(-0.5), DVec3::splat(1.5)), 0.05, 0.3, 0.05)
            .unwrap();
        assert!(
            (grid.distance(DVec3::new(0.5, 0.0, 0.5)) + 0.05).abs() < 1e-5,
            "in the shell"
        );
        assert!((grid.distance(DVec3::new(0.5, 0.2, 0.5)) - 0.15).abs() < 1e-5);
        let mut valley = LevelGeometry::<Space3>::new();
        // z = const rows; height y = x^2 / 2 sampled at x = -1, 0, 1.
        let h = |x: f64, z: f64| DVec3::new(x, 0.5 * x * x, z);
        let tris = vec![
            [h(-1.0, -1.0), h(0.0, -1.0), h(0.0, 1.0)],
            [h(-1.0, -1.0), h(0.0, 1.0), h(-1.0, 1.0)],
            [h(0.0, -1.0), h(1.0, -1.0), h(1.0, 1.0)],
            [h(0.0, -1.0), h(1.0, 1.0), h(0.0, 1.0)],
        ];
        valley.add_height_field(&tris);
        let grid = valley
            .bake((DVec3::splat(-1.0), DVec3::splat(1.0)), 0.05, 0.3, 0.05)
            .unwrap();
        assert!(
            grid.distance(DVec3::new(0.0, -0.2, 0.0)) < -0.19,
            "below the valley floor"
        );
        // Above the V's tip: the distance to its sides, y = |x| / 2.
        let side = 0.2 / 1.25f64.sqrt();
        assert!(
            (grid.distance(DVec3::new(0.0, 0.2, 0.0)) - side).abs() < 1e-5,
            "above it"
        );
    }

    /// The bake runs over rows or layers of points in parallel: one thread or four give the
    /// same bits, for solids, shells and a height field in 3D and tiles in 2D.
    #[test]
    fn the_bake_does_not_depend_on_the_threads() {
        let in_pool = |threads: usize, bake: &(dyn Fn() -> Vec<f32> + Sync)| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(bake)
        };
        let mut level = LevelGeometry::<Space3>::new();
        level.add_mesh(&cube(DVec3::ZERO, DVec3::new(1.0, 0.5, 1.0)), 0.2);
        level.add_mesh(&cube(DVec3::new(0.2, 0.6, 0.2), DVec3::new(0.4, 0.9, 0.4))[4..6], 0.2);
        let bake_3d = || {
            level
                .bake((DVec3::splat(-0.5), DVec3::splat(1.5)), 0.05, 0.3, 0.05)
                .unwrap()
                .values
        };
        let one = in_pool(1, &bake_3d);
        assert!(one.iter().any(|&d| d < 0.0), "the 3D grid has an inside");
        assert!(one == in_pool(4, &bake_3d), "3D: 1 and 4 threads differ");
        let mut tiles = LevelGeometry::<Space2>::new();
        let squares: Vec<Vec<DVec2>> = (0..8).map(|i| square(i as f64 * 16.0, 64.0, 16.0)).collect();
        tiles.add_polygons(&squares, 2.0);
        let bake_2d = || {
            tiles
                .bake((DVec2::new(-16.0, 0.0), DVec2::new(144.0, 96.0)), 2.0, 12.0, 4.0)
                .unwrap()
                .values
        };
        assert!(
            in_pool(1, &bake_2d) == in_pool(4, &bake_2d),
            "2D: 1 and 4 threads differ"
        );
    }

    #[test]
    fn a_grid_too_large_is_refused_with_its_size() {
        let mut level = LevelGeometry::<Space3>::new();
        level.add_mesh(&cube(DVec3::ZERO, DVec3::ONE), 0.1);
        let error = level
            .bake((DVec3::ZERO, DVec3::splat(100.0)), 0.01, 0.1, 0.01)
            .unwrap_err();
        assert!(
            error.contains("1000") && error.contains(&MAX_GRID_POINTS.to_string()),
            "{error}"
        );
    }
}
