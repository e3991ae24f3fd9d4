//! A coarse field of the fluid for gameplay: the tank cut into cells of about one smoothing
//! radius, each with the fraction of it filled with water and the water's mean velocity, and
//! per column (the cells above one another along y) the height of the water's top. Built from
//! the particles on the CPU ([`FieldSums::from_particles`]) or from the GPU's fixed-point sums
//! ([`FieldSums::from_fixed`]), which bin the particles the same way; sampled with multilinear
//! interpolation between cell centres. Generic over the dimension.
//!
//! The fill is the cell's share of the particles over the number a cell holds at rest: its
//! volume over `particle_spacing^DIM`, the spawn lattice's volume per particle (the same rest
//! volume the bodies' mass scale uses). Each particle is shared between the cells whose centres
//! surround it with multilinear weights ("cloud in cell"): a cell of 2.5 spacings holds 4 or 9
//! particles of a lattice by where its edges fall, and counting them would alias the lattice
//! into the fill. A settled fluid is a few per cent denser than the lattice, so the fill is
//! clamped to 1. The mean velocity is that of the particles inside the cell.

use crate::{Collider, FluidParams, Space};

/// Most cells a field has: a tank with more cells of one smoothing radius gets bigger cells.
pub const MAX_FIELD_CELLS: usize = 65536;
/// The unit of the GPU's velocity sums, as a fraction of `max_speed`: an i32 sum holds 2^15
/// particles at `max_speed` in one cell, far more than a cell of one smoothing radius holds.
pub const FIELD_VELOCITY_QUANTUM_FRACTION: f64 = 1.0 / 65536.0;
/// The fill from which a point counts as under water, and a cell as below the surface.
pub const SUBMERGED_FILL: f64 = 0.5;
/// Words per cell of the GPU's sums: the particles inside it, the sum of their velocities (3D:
/// x, y, z; 2D leaves z 0) and the cell's share of the particles, as i32 (the last two in fixed
/// point).
pub const FIELD_CELL_WORDS: usize = 5;
/// The unit of the GPU's particle shares: an i32 holds 2^19 particles' worth in one cell.
pub const FIELD_SHARE_QUANTUM: f64 = 1.0 / 4096.0;

/// How the tank is cut into cells.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FieldGrid<S: Space> {
    /// The tank's lower corner.
    pub origin: S::Vector,
    /// The tank's upper corner.
    pub end: S::Vector,
    /// A cell's edge on each axis (the tank's extent over its cells there).
    pub cell_size: S::Vector,
    /// Cells on each axis (1 past the dimension's).
    pub dims: [usize; 3],
    /// Particles a cell holds at rest.
    pub rest_particles: f64,
    /// +1 where the water's top is towards +y (gravity points down y, as in 3D), -1 where it is
    /// towards -y (Godot's 2D, whose y points down).
    pub up: f64,
}

impl<S: Space> FieldGrid<S> {
    /// Cells of about `smoothing_radius` over the bounds of `params` (bigger where that would be
    /// more than [`MAX_FIELD_CELLS`]), fitted so that they tile the bounds exactly.
    pub fn new(params: &FluidParams<S>) -> Self {
        let extent = |axis: usize| {
            let e = params.bounds_max[axis] - params.bounds_min[axis];
            if e.is_finite() && e > 0.0 {
                e
            } else {
                1.0
            }
        };
        let mut edge = params.smoothing_radius.max(1e-9);
        let mut dims = [1usize; 3];
        loop {
            for (axis, n) in dims.iter_mut().enumerate().take(S::DIM) {
                *n = ((extent(axis) / edge).ceil() as usize).clamp(1, MAX_FIELD_CELLS);
            }
            let cells: usize = dims.iter().product();
            if cells <= MAX_FIELD_CELLS {
                break;
            }
            edge *= (cells as f64 / MAX_FIELD_CELLS as f64).powf(1.0 / S::DIM as f64) * 1.01;
        }
        let mut cell_size = S::splat(0.0);
        let mut volume = 1.0;
        for axis in 0..S::DIM {
            cell_size[axis] = extent(axis) / dims[axis] as f64;
            volume *= cell_size[axis];
        }
        let spacing = params.particle_spacing.max(1e-9);
        FieldGrid {
            origin: params.bounds_min,
            end: params.bounds_max,
            cell_size,
            dims,
            rest_particles: volume / spacing.powi(S::DIM as i32),
            up: if params.gravity[1] > 0.0 { -1.0 } else { 1.0 },
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    /// Whether the grid has no cells (never: every axis has one at least).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell of a particle at `p`, clamped into the grid (the GPU bins the same way).
    pub fn bin(&self, p: S::Vector) -> usize {
        let mut index = 0;
        for axis in (0..S::DIM).rev() {
            let u = ((p[axis] - self.origin[axis]) / self.cell_size[axis]).floor();
            let c = if u.is_nan() {
                0
            } else {
                u.clamp(0.0, (self.dims[axis] - 1) as f64) as usize
            };
            index = index * self.dims[axis] + c;
        }
        index
    }

    /// The cells that share a particle at `p` and their shares (summing to 1): the cells
    /// whose centres surround it, multilinear weights, folded into the edge cells at the walls
    /// (the GPU shares the same way).
    pub fn shares(&self, p: S::Vector) -> impl Iterator<Item = (usize, f64)> + '_ {
        let mut base = [0i64; 3];
        let mut t = [0.0f64; 3];
        for axis in 0..S::DIM {
            let u = (p[axis] - self.origin[axis]) / self.cell_size[axis] - 0.5;
            let u = if u.is_nan() {
                0.0
            } else {
                u.clamp(-1.0, self.dims[axis] as f64)
            };
            let lo = u.floor();
            base[axis] = lo as i64;
            t[axis] = u - lo;
        }
        (0..1usize << S::DIM).map(move |mask| {
            let mut index = 0;
            let mut w = 1.0;
            for axis in (0..S::DIM).rev() {
                let up = mask >> axis & 1 == 1;
                let c = (base[axis] + i64::from(up)).clamp(0, self.dims[axis] as i64 - 1) as usize;
                w *= if up { t[axis] } else { 1.0 - t[axis] };
                index = index * self.dims[axis] + c;
            }
            (index, w)
        })
    }

    /// The index of the cell at `c` (axes past the dimension's 0).
    fn index(&self, c: [usize; 3]) -> usize {
        c[0] + self.dims[0] * (c[1] + self.dims[1] * c[2])
    }

    /// Whether `p` lies in the bounds (false for a non-finite point).
    pub fn contains(&self, p: S::Vector) -> bool {
        (0..S::DIM).all(|axis| p[axis] >= self.origin[axis] && p[axis] <= self.end[axis])
    }

    /// The y of the water's bottom: the bounds' side that gravity points to.
    pub fn bottom(&self) -> f64 {
        if self.up > 0.0 {
            self.origin[1]
        } else {
            self.end[1]
        }
    }

    /// Per axis in `axes`, the two cell coordinates around `p` and the weight of the second
    /// (cell centres; clamped at the edges), for multilinear interpolation.
    fn stencil(&self, p: S::Vector, axes: &[usize]) -> [(usize, usize, f64); 3] {
        let mut out = [(0, 0, 0.0); 3];
        for &axis in axes {
            let u = (p[axis] - self.origin[axis]) / self.cell_size[axis] - 0.5;
            let last = self.dims[axis] - 1;
            let lo = u.floor().clamp(0.0, last as f64) as usize;
            let hi = (lo + 1).min(last);
            out[axis] = (lo, hi, (u - lo as f64).clamp(0.0, 1.0));
        }
        out
    }

    /// The cells around `p` on `axes` with their interpolation weights (the other axes at 0).
    fn corners(&self, p: S::Vector, axes: &[usize]) -> impl Iterator<Item = ([usize; 3], f64)> {
        let s = self.stencil(p, axes);
        let axes: Vec<usize> = axes.to_vec();
        (0..1usize << axes.len()).map(move |mask| {
            let mut c = [0usize; 3];
            let mut w = 1.0;
            for (bit, &axis) in axes.iter().enumerate() {
                let (lo, hi, t) = s[axis];
                if mask >> bit & 1 == 1 {
                    c[axis] = hi;
                    w *= t;
                } else {
                    c[axis] = lo;
                    w *= 1.0 - t;
                }
            }
            (c, w)
        })
    }
}

/// Per cell, the particles in it, the sum of their velocities, and its share of the particles
/// ([`FieldGrid::shares`]).
#[derive(Clone, Debug, PartialEq)]
pub struct FieldSums<S: Space> {
    /// Particles per cell.
    pub counts: Vec<u32>,
    /// Their velocities' sum per cell.
    pub velocity_sums: Vec<S::Vector>,
    /// The cell's share of the particles.
    pub shares: Vec<f64>,
}

impl<S: Space> FieldSums<S> {
    /// Bins particles at `positions` with `velocities` into the cells of `grid`.
    pub fn from_particles(grid: &FieldGrid<S>, positions: &[S::Vector], velocities: &[S::Vector]) -> Self {
        let mut sums = FieldSums {
            counts: vec![0; grid.len()],
            velocity_sums: vec![S::splat(0.0); grid.len()],
            shares: vec![0.0; grid.len()],
        };
        for (&x, &v) in positions.iter().zip(velocities) {
            let cell = grid.bin(x);
            sums.counts[cell] += 1;
            sums.velocity_sums[cell] += v;
            for (cell, w) in grid.shares(x) {
                sums.shares[cell] += w;
            }
        }
        sums
    }

    /// The GPU's sums: [`FIELD_CELL_WORDS`] i32 words per cell (count, the velocity in units
    /// of `quantum`, the share in [`FIELD_SHARE_QUANTUM`]); missing cells are empty.
    pub fn from_fixed(grid: &FieldGrid<S>, words: &[i32], quantum: f64) -> Self {
        let mut sums = FieldSums {
            counts: vec![0; grid.len()],
            velocity_sums: vec![S::splat(0.0); grid.len()],
            shares: vec![0.0; grid.len()],
        };
        for (cell, w) in words.chunks_exact(FIELD_CELL_WORDS).take(grid.len()).enumerate() {
            sums.counts[cell] = w[0].max(0) as u32;
            sums.shares[cell] = w[4] as f64 * FIELD_SHARE_QUANTUM;
            let sum: &mut S::Vector = &mut sums.velocity_sums[cell];
            for axis in 0..S::DIM {
                sum[axis] = w[1 + axis] as f64 * quantum;
            }
        }
        sums
    }
}

/// What the water does to a body: its shapes' volume, the part of it under water, and the
/// water's mean velocity over that part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Submersion<S: Space> {
    /// The shapes' volume (units^DIM; area in 2D), as sampled.
    pub volume: f64,
    /// The part of it under water: the fill summed over the shapes.
    pub submerged_volume: f64,
    /// The water's velocity averaged over the water in the shapes' volume, weighted by its fill
    /// (0 where none is).
    pub velocity: S::Vector,
}

impl<S: Space> Submersion<S> {
    /// The submerged share of the volume, 0..1 (0 for shapes of no volume).
    pub fn fraction(&self) -> f64 {
        if self.volume > 0.0 {
            (self.submerged_volume / self.volume).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// The acceleration the water gives a body of density `body_density` moving at
    /// `velocity` under `gravity`, in water of density `water_density`: Archimedes' buoyancy
    /// over the body's mass (`water_density * submerged_volume * -gravity` over
    /// `body_density * volume`), and a drag that brings the body to the water's velocity at
    /// the rate `drag` (1/s) times the submerged fraction. Zero out of the water.
    pub fn acceleration(
        &self,
        water_density: f64,
        body_density: f64,
        gravity: S::Vector,
        velocity: S::Vector,
        drag: f64,
    ) -> S::Vector {
        let fraction = self.fraction();
        if fraction <= 0.0 || body_density.is_nan() || body_density <= 0.0 {
            return S::splat(0.0);
        }
        -gravity * (fraction * water_density / body_density) + (self.velocity - velocity) * (drag * fraction)
    }
}

/// The field of one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FluidField<S: Space> {
    /// Its cells.
    pub grid: FieldGrid<S>,
    fill: Vec<f64>,
    velocity: Vec<S::Vector>,
    /// Whether a particle is inside the cell (its mean velocity is known).
    occupied: Vec<bool>,
    /// Per column (x fastest, then z), the water's depth in cells from the bottom.
    depth: Vec<f64>,
}

impl<S: Space> FluidField<S> {
    /// The field of `sums` over `grid`.
    pub fn new(grid: FieldGrid<S>, sums: &FieldSums<S>) -> Self {
        let fill: Vec<f64> = sums
            .shares
            .iter()
            .map(|&n| (n / grid.rest_particles).clamp(0.0, 1.0))
            .collect();
        let velocity = sums
            .counts
            .iter()
            .zip(&sums.velocity_sums)
            .map(|(&n, &v)| if n > 0 { v / n as f64 } else { S::splat(0.0) })
            .collect();
        let (nx, ny, nz) = (grid.dims[0], grid.dims[1], grid.dims[2]);
        let mut depth = Vec::with_capacity(nx * nz);
        for z in 0..nz {
            for x in 0..nx {
                // Layer j counted from the bottom.
                let at = |j: usize| {
                    let y = if grid.up > 0.0 { j } else { ny - 1 - j };
                    fill[grid.index([x, y, z])]
                };
                depth.push(column_depth(ny, at));
            }
        }
        FluidField {
            grid,
            fill,
            velocity,
            occupied: sums.counts.iter().map(|&n| n > 0).collect(),
            depth,
        }
    }

    /// The fill of cell `index` (0..1).
    pub fn cell_fill(&self, index: usize) -> f64 {
        self.fill[index]
    }

    /// The mean velocity in cell `index` (0 where it is empty).
    pub fn cell_velocity(&self, index: usize) -> S::Vector {
        self.velocity[index]
    }

    /// The fraction of the water there is at `p`, 0..1, interpolated between cell centres; 0
    /// outside the bounds.
    pub fn sample_fill(&self, p: S::Vector) -> f64 {
        if !self.grid.contains(p) {
            return 0.0;
        }
        let axes: Vec<usize> = (0..S::DIM).collect();
        self.grid
            .corners(p, &axes)
            .map(|(c, w)| w * self.fill[self.grid.index(c)])
            .sum()
    }

    /// The water's velocity at `p`: the cells' mean velocities interpolated with their fill as
    /// weights (cells without a particle inside have none, so empty cells near the surface do
    /// not slow it); 0 outside the bounds and where no water is near.
    pub fn sample_velocity(&self, p: S::Vector) -> S::Vector {
        self.velocity_at(p).unwrap_or(S::splat(0.0))
    }

    /// [`Self::sample_velocity`], `None` where it is not known.
    fn velocity_at(&self, p: S::Vector) -> Option<S::Vector> {
        if !self.grid.contains(p) {
            return None;
        }
        let axes: Vec<usize> = (0..S::DIM).collect();
        let (mut sum, mut weight) = (S::splat(0.0), 0.0);
        for (c, w) in self.grid.corners(p, &axes) {
            let i = self.grid.index(c);
            let w = if self.occupied[i] { w * self.fill[i] } else { 0.0 };
            sum += self.velocity[i] * w;
            weight += w;
        }
        (weight > 0.0).then(|| sum / weight)
    }

    /// Whether `p` is under water: the fill there is at least [`SUBMERGED_FILL`].
    pub fn is_submerged(&self, p: S::Vector) -> bool {
        self.sample_fill(p) >= SUBMERGED_FILL
    }

    /// The y of the water's top in the column through `p` (its y is ignored), interpolated
    /// between column centres; the bottom of the bounds where there is no water, and `None`
    /// outside the bounds.
    pub fn surface_height(&self, p: S::Vector) -> Option<f64> {
        let across: Vec<usize> = (0..S::DIM).filter(|&a| a != 1).collect();
        let inside = across
            .iter()
            .all(|&a| p[a] >= self.grid.origin[a] && p[a] <= self.grid.end[a]);
        if !inside {
            return None;
        }
        let depth: f64 = self
            .grid
            .corners(p, &across)
            .map(|(c, w)| w * self.depth[c[0] + self.grid.dims[0] * c[2]])
            .sum();
        Some(self.grid.bottom() + self.grid.up * depth * self.grid.cell_size[1])
    }

    /// How far `colliders` (a body's shapes, in the fluid's frame) are under water: each
    /// shape's bounding cube sampled on a lattice of `samples` points a side, the points inside
    /// the shape weighted by their volume and by how far they are under water: the fill there,
    /// or where it is more, 1 below the water level (fading over one cell around it). A body
    /// the fluid flows around has no water inside it, but what lies below the level displaces
    /// water all the same; the level is the higher of the point's column's surface and the
    /// mean surface of the columns one cell beside the shape (the shape's own columns hold
    /// less water than the level). Shapes without a finite bound (half spaces, 3D convex hulls)
    /// are left out.
    pub fn submersion(&self, colliders: &[Collider<S>], samples: usize) -> Submersion<S> {
        let mut out = Submersion {
            volume: 0.0,
            submerged_volume: 0.0,
            velocity: S::splat(0.0),
        };
        let samples = samples.max(1);
        // The water's velocity is averaged where there is water.
        let mut wet = 0.0;
        for collider in colliders {
            let r = collider.shape.bounding_radius();
            if !(r.is_finite() && r > 0.0) {
                continue;
            }
            let beside = self.level_beside(collider.centre, r);
            let step = 2.0 * r / samples as f64;
            let volume = step.powi(S::DIM as i32);
            for k in 0..samples.pow(S::DIM as u32) {
                let mut x = collider.centre;
                let mut rest = k;
                for axis in 0..S::DIM {
                    x[axis] += -r + step * ((rest % samples) as f64 + 0.5);
                    rest /= samples;
                }
                if collider.distance(x) >= 0.0 {
                    continue;
                }
                let up = self.grid.up;
                let level = match (self.surface_height(x), beside) {
                    (Some(a), Some(b)) => Some(if up * (b - a) > 0.0 { b } else { a }),
                    (a, b) => a.or(b),
                };
                let below = level.map_or(0.0, |top| {
                    (up * (top - x[1]) / self.grid.cell_size[1] + 0.5).clamp(0.0, 1.0)
                });
                let fill = self.sample_fill(x);
                out.volume += volume;
                out.submerged_volume += volume * fill.max(below);
                if let Some(v) = self.velocity_at(x) {
                    out.velocity += v * (volume * fill);
                    wet += volume * fill;
                }
            }
        }
        if wet > 0.0 {
            out.velocity = out.velocity / wet;
        }
        out
    }
}

impl<S: Space> FluidField<S> {
    /// The mean surface height of the columns one cell beyond `reach` of `centre` on each
    /// horizontal axis, those inside the bounds.
    fn level_beside(&self, centre: S::Vector, reach: f64) -> Option<f64> {
        let (mut sum, mut count) = (0.0, 0);
        for axis in (0..S::DIM).filter(|&a| a != 1) {
            for sign in [-1.0, 1.0] {
                let mut p = centre;
                p[axis] += sign * (reach + self.grid.cell_size[axis]);
                if let Some(y) = self.surface_height(p) {
                    sum += y;
                    count += 1;
                }
            }
        }
        (count > 0).then(|| sum / count as f64)
    }
}

/// The water's depth in cells of a column of `layers` cells whose fill from the bottom up is
/// `fill(j)`: up to the top of the highest cell at least [`SUBMERGED_FILL`] full (below it the
/// water is taken as continuous, so a splash above does not count), that cell counted by its
/// fill and the one above it by its own (the surface runs through one of the two).
fn column_depth(layers: usize, fill: impl Fn(usize) -> f64) -> f64 {
    let top = (0..layers).rev().find(|&j| fill(j) >= SUBMERGED_FILL);
    let above = |j: usize| if j < layers { fill(j) } else { 0.0 };
    match top {
        Some(k) => k as f64 + fill(k) + above(k + 1),
        None => above(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Shape, Space2, Space3};
    use glam::{DVec2, DVec3};

    fn params2() -> FluidParams<Space2> {
        FluidParams {
            bounds_min: DVec2::ZERO,
            bounds_max: DVec2::new(100.0, 60.0),
            smoothing_radius: 10.0,
            particle_spacing: 2.0,
            gravity: DVec2::new(0.0, 980.0),
            ..FluidParams::<Space2>::realtime()
        }
    }

    /// Particles on the rest lattice from `from` to `to`, moving at `velocity(x)`.
    fn lattice2(from: DVec2, to: DVec2, spacing: f64) -> Vec<DVec2> {
        let mut out = Vec::new();
        let mut y = from.y + 0.5 * spacing;
        while y < to.y {
            let mut x = from.x + 0.5 * spacing;
            while x < to.x {
                out.push(DVec2::new(x, y));
                x += spacing;
            }
            y += spacing;
        }
        out
    }

    #[test]
    fn cells_tile_the_bounds_and_are_capped() {
        let grid = FieldGrid::new(&params2());
        assert_eq!(grid.dims, [10, 6, 1]);
        assert_eq!(grid.rest_particles, 25.0);
        assert_eq!(grid.up, -1.0);
        assert_eq!(grid.bottom(), 60.0);
        let big = FluidParams {
            bounds_max: DVec3::new(1000.0, 1000.0, 1000.0),
            smoothing_radius: 1.0,
            ..FluidParams::<Space3>::realtime()
        };
        let grid = FieldGrid::new(&big);
        assert!(
            grid.len() <= MAX_FIELD_CELLS && grid.len() > MAX_FIELD_CELLS / 2,
            "{:?}",
            grid.dims
        );
        assert_eq!(grid.up, 1.0);
    }

    /// The bottom 30 of 60 units full (2D's y down: the bottom is y = 60): full cells at
    /// mid-depth, none above, the surface at y = 30, and the water's velocity where it is.
    #[test]
    fn a_lattice_pool_fills_its_cells_up_to_its_surface() {
        let params = params2();
        let grid = FieldGrid::new(&params);
        let x = lattice2(DVec2::new(0.0, 30.0), DVec2::new(100.0, 60.0), 2.0);
        let v: Vec<DVec2> = x.iter().map(|p| DVec2::new(p.x * 0.1, 0.0)).collect();
        let field = FluidField::new(grid, &FieldSums::from_particles(&grid, &x, &v));
        assert!((field.sample_fill(DVec2::new(50.0, 45.0)) - 1.0).abs() < 1e-12);
        assert_eq!(field.sample_fill(DVec2::new(50.0, 15.0)), 0.0);
        assert!(field.is_submerged(DVec2::new(3.0, 58.0)));
        assert!(!field.is_submerged(DVec2::new(3.0, 20.0)));
        let surface = field.surface_height(DVec2::new(37.0, 0.0)).unwrap();
        assert!((surface - 30.0).abs() < 1e-9, "{surface}");
        // Cell (4, 4)'s mean velocity is its centre's, 4.5; interpolated linearly between.
        let at = field.sample_velocity(DVec2::new(45.0, 45.0));
        assert!((at.x - 4.5).abs() < 1e-9, "{at}");
        let between = field.sample_velocity(DVec2::new(50.0, 45.0));
        assert!((between.x - 5.0).abs() < 1e-9, "{between}");
        // Near the surface, the empty cell above does not slow the water.
        let top = field.sample_velocity(DVec2::new(45.0, 31.0));
        assert!((top.x - 4.5).abs() < 1e-9, "{top}");
    }

    /// A surface inside a cell: the depth counts the partial cell by its fill.
    #[test]
    fn the_surface_runs_through_a_partial_cell() {
        let params = params2();
        let grid = FieldGrid::new(&params);
        let x = lattice2(DVec2::new(0.0, 34.0), DVec2::new(100.0, 60.0), 2.0);
        let v = vec![DVec2::ZERO; x.len()];
        let field = FluidField::new(grid, &FieldSums::from_particles(&grid, &x, &v));
        let surface = field.surface_height(DVec2::new(50.0, 0.0)).unwrap();
        assert!((surface - 34.0).abs() < 1e-9, "{surface}");
        // A drop above the pool is not its surface.
        let mut x = x;
        x.extend(lattice2(DVec2::new(40.0, 0.0), DVec2::new(50.0, 4.0), 2.0));
        let v = vec![DVec2::ZERO; x.len()];
        let field = FluidField::new(grid, &FieldSums::from_particles(&grid, &x, &v));
        let surface = field.surface_height(DVec2::new(45.0, 0.0)).unwrap();
        assert!((surface - 34.0).abs() < 1e-9, "{surface}");
        // No water: the bottom.
        let empty = FluidField::new(grid, &FieldSums::from_particles(&grid, &[], &[]));
        assert_eq!(empty.surface_height(DVec2::new(45.0, 0.0)), Some(60.0));
    }

    #[test]
    fn queries_outside_the_bounds_answer_nothing() {
        let grid = FieldGrid::new(&params2());
        let x = lattice2(DVec2::ZERO, DVec2::new(100.0, 60.0), 2.0);
        let v = vec![DVec2::ONE; x.len()];
        let field = FluidField::new(grid, &FieldSums::from_particles(&grid, &x, &v));
        for p in [
            DVec2::new(-1.0, 30.0),
            DVec2::new(50.0, 61.0),
            DVec2::new(f64::NAN, 30.0),
            DVec2::new(f64::INFINITY, 30.0),
        ] {
            assert_eq!(field.sample_fill(p), 0.0, "{p}");
            assert_eq!(field.sample_velocity(p), DVec2::ZERO, "{p}");
            assert!(!field.is_submerged(p));
        }
        assert_eq!(field.surface_height(DVec2::new(101.0, 0.0)), None);
        assert_eq!(field.surface_height(DVec2::new(f64::NAN, 0.0)), None);
        // Particles outside the grid (a NaN one too) are clamped into it, never out of range.
        let sums = FieldSums::from_particles(&grid, &[DVec2::new(-5.0, 1e9), DVec2::NAN], &[DVec2::ZERO; 2]);
        assert_eq!(sums.counts.iter().sum::<u32>(), 2);
        assert!((sums.shares.iter().sum::<f64>() - 2.0).abs() < 1e-12);
    }

    /// The GPU's fixed-point words decode to the same sums.
    #[test]
    fn fixed_point_sums_decode() {
        let grid = FieldGrid::new(&params2());
        let quantum = 0.01;
        let mut words = vec![0i32; grid.len() * FIELD_CELL_WORDS];
        words[FIELD_CELL_WORDS * 7..FIELD_CELL_WORDS * 8].copy_from_slice(&[3, -150, 200, 0, 6144]);
        let sums = FieldSums::<Space2>::from_fixed(&grid, &words, quantum);
        assert_eq!(sums.counts[7], 3);
        assert!((sums.velocity_sums[7] - DVec2::new(-1.5, 2.0)).length() < 1e-12);
        assert_eq!(sums.counts.iter().sum::<u32>(), 3);
        assert_eq!(sums.shares[7], 1.5);
    }

    /// Half under water, a body of half the water's density floats (buoyancy cancels its
    /// weight); drag pulls it towards the current; out of the water nothing acts.
    #[test]
    fn buoyancy_balances_the_weight_of_a_floating_body() {
        let half = Submersion::<Space2> {
            volume: 2.0,
            submerged_volume: 1.0,
            velocity: DVec2::new(3.0, 0.0),
        };
        let g = DVec2::new(0.0, 980.0);
        let a = half.acceleration(0.001, 0.0005, g, DVec2::ZERO, 0.0);
        assert!((a + g).length() < 1e-9, "{a}");
        let pulled = half.acceleration(0.001, 0.0005, DVec2::ZERO, DVec2::new(1.0, 0.0), 2.0);
        assert!((pulled - DVec2::new(2.0, 0.0)).length() < 1e-12, "{pulled}");
        let dry = Submersion::<Space2> {
            submerged_volume: 0.0,
            ..half
        };
        assert_eq!(dry.acceleration(0.001, 0.0005, g, DVec2::ONE, 2.0), DVec2::ZERO);
    }

    /// A ball half in a 3D pool is half submerged and feels the water's current; one in the
    /// air is not.
    #[test]
    fn a_ball_at_the_surface_is_half_under() {
        let params = FluidParams {
            bounds_min: DVec3::ZERO,
            bounds_max: DVec3::new(1.0, 1.0, 1.0),
            smoothing_radius: 0.1,
            particle_spacing: 0.025,
            gravity: DVec3::new(0.0, -9.8, 0.0),
            ..FluidParams::<Space3>::realtime()
        };
        let grid = FieldGrid::new(&params);
        let mut x = Vec::new();
        let s = 0.025;
        for i in 0..40 {
            for j in 0..20 {
                for k in 0..40 {
                    x.push(DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * s);
                }
            }
        }
        let v = vec![DVec3::new(0.3, 0.0, 0.0); x.len()];
        let field = FluidField::new(grid, &FieldSums::from_particles(&grid, &x, &v));
        let surface = field.surface_height(DVec3::new(0.5, 0.0, 0.5)).unwrap();
        assert!((surface - 0.5).abs() < 1e-9, "{surface}");
        let ball = |y: f64| {
            Collider::fixed(
                Shape::Ball { radius: 0.2 },
                DVec3::new(0.5, y, 0.5),
                [0.0, 0.0, 0.0, 1.0],
            )
        };
        let half = field.submersion(&[ball(0.5)], 16);
        let volume = 4.0 / 3.0 * std::f64::consts::PI * 0.2f64.powi(3);
        assert!((half.volume / volume - 1.0).abs() < 0.05, "{} of {volume}", half.volume);
        assert!((half.fraction() - 0.5).abs() < 0.05, "{}", half.fraction());
        assert!((half.velocity - DVec3::new(0.3, 0.0, 0.0)).length() < 1e-9);
        let under = field.submersion(&[ball(0.25)], 16);
        assert!(under.fraction() > 0.95, "{}", under.fraction());
        // The fluid flows around a body: no water inside it, but half of it is still below the
        // surface.
        let outside: Vec<DVec3> = x
            .iter()
            .copied()
            .filter(|p| (*p - DVec3::new(0.5, 0.5, 0.5)).length() > 0.2)
            .collect();
        let v = vec![DVec3::ZERO; outside.len()];
        let around = FluidField::new(grid, &FieldSums::from_particles(&grid, &outside, &v));
        let displaced = around.submersion(&[ball(0.5)], 16);
        assert!((displaced.fraction() - 0.5).abs() < 0.1, "{}", displaced.fraction());
        let dry = field.submersion(&[ball(0.85)], 16);
        assert_eq!(dry.fraction(), 0.0);
        assert_eq!(dry.velocity, DVec3::ZERO);
    }
}
