//! The dimension of the simulation as a type.
//!
//! The solver, the spatial hash and the spawner are written once, generic over
//! [`Space`]; [`Space2`] and [`Space3`] supply everything that depends on the
//! number of axes (vector type, integer cell type, kernel normalisation,
//! neighbour cell order, cell hash and the direction used for coincident pairs).

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Index, IndexMut, Mul, Neg, Sub, SubAssign};

use glam::{DVec2, DVec3, IVec2, IVec3};

/// Large primes the cell hash multiplies the x, y and z cell coordinates by.
///
/// Part of the CPU/GPU contract: the GPU hashes cells with the same primes.
pub const HASH_PRIMES: [u32; 3] = [15823, 9737333, 440817757];

/// A simulation dimension (2D or 3D), used as a type parameter.
pub trait Space: Copy + Debug + PartialEq + Send + Sync + 'static {
    /// The f64 vector of this dimension (`DVec2` or `DVec3`).
    type Vector: Copy
        + Debug
        + PartialEq
        + Default
        + Send
        + Sync
        + Add<Output = Self::Vector>
        + Sub<Output = Self::Vector>
        + Neg<Output = Self::Vector>
        + Mul<f64, Output = Self::Vector>
        + Div<f64, Output = Self::Vector>
        + AddAssign
        + SubAssign
        + Index<usize, Output = f64>
        + IndexMut<usize>;

    /// Integer cell coordinates of this dimension (`IVec2` or `IVec3`).
    type Cell: Copy + Debug + Eq + Send + Sync + Add<Output = Self::Cell>;

    /// Number of axes.
    const DIM: usize;

    /// Normalisation of the spiky² kernel: `W = C (h-d)² / h^(DIM+2)`.
    const SPIKY2_NORM: f64;
    /// Normalisation of the spiky³ kernel: `W = C (h-d)³ / h^(DIM+3)`.
    const SPIKY3_NORM: f64;
    /// Normalisation of the poly6 kernel: `W = C (h²-d²)³ / h^(2·3+DIM)`.
    const POLY6_NORM: f64;

    /// The neighbour cell offsets in the fixed order both CPU and GPU visit
    /// them: x innermost, then y, then z (each from -1 to 1).
    const NEIGHBOUR_OFFSETS: &'static [Self::Cell];

    /// Most entries of a particle's neighbour list (itself included): about
    /// 2.5x a rest neighbourhood at `h` = 2.5 spacings, so only a fluid
    /// compressed far beyond rest fills it (see [`crate::NeighbourLists`]).
    const MAX_NEIGHBOURS: usize;

    /// Most slots a walk over a particle's cells visits (the cells' particles, within `h` or
    /// not): many particles in few cells (a tank smaller than a cell, a smoothing radius
    /// far above the spacing, a pile spawned at one point) would otherwise make one pass
    /// quadratic in N and could hang the device. At the presets' rest spacing a walk visits
    /// about an eighth of it, and where a lattice is compressed until its lists overflow a
    /// third (2D) or two thirds (3D), so it binds only in a fluid whose lists already left
    /// neighbours out; a capped walk counts as a list overflow.
    const MAX_VISITED: usize;

    /// The cell containing `p` for cells of edge `cell_size`:
    /// `floor(p / cell_size)` per axis, as i32.
    fn cell_of(p: Self::Vector, cell_size: f64) -> Self::Cell;

    /// Hash of a cell: the wrapping sum of `(cell_axis as u32) * HASH_PRIMES[axis]`.
    fn cell_hash(cell: Self::Cell) -> u32;

    /// Unit direction from particle `i` towards particle `j` used when the two
    /// sit (almost) on top of each other and their offset has no direction.
    ///
    /// Derived from `pair_hash(min(i, j), max(i, j))`, and exactly negated for
    /// the swapped pair so the pair forces stay equal and opposite.
    fn coincident_direction(i: u32, j: u32) -> Self::Vector;

    /// Dot product.
    fn dot(a: Self::Vector, b: Self::Vector) -> f64;

    /// Vector with every component equal to `v`.
    fn splat(v: f64) -> Self::Vector;
}

/// Two-dimensional space (`DVec2`, `IVec2`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Space2;

/// Three-dimensional space (`DVec3`, `IVec3`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Space3;

/// The PCG hash (Jarzynski & Olano 2020): cheap, good avalanche, and trivial
/// to write identically in a shader.
pub fn pcg_hash(x: u32) -> u32 {
    let state = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Symmetric hash of an unordered particle pair: `pcg_hash(lo ^ pcg_hash(hi))`
/// with `lo = min(i, j)`, `hi = max(i, j)`.
pub fn pair_hash(i: u32, j: u32) -> u32 {
    let (lo, hi) = if i < j { (i, j) } else { (j, i) };
    pcg_hash(lo ^ pcg_hash(hi))
}

/// Maps a 32-bit hash to an angle in `[0, 2π)`.
fn hash_to_angle(h: u32) -> f64 {
    h as f64 * (std::f64::consts::TAU / 4_294_967_296.0)
}

/// The sign that makes a pair direction antisymmetric: `+1` when `i < j`.
fn pair_sign(i: u32, j: u32) -> f64 {
    if i < j {
        1.0
    } else {
        -1.0
    }
}

const fn offsets2() -> [IVec2; 9] {
    let mut out = [IVec2::ZERO; 9];
    let mut k = 0;
    let mut oy = -1;
    while oy <= 1 {
        let mut ox = -1;
        while ox <= 1 {
            out[k] = IVec2::new(ox, oy);
            k += 1;
            ox += 1;
        }
        oy += 1;
    }
    out
}

const fn offsets3() -> [IVec3; 27] {
    let mut out = [IVec3::ZERO; 27];
    let mut k = 0;
    let mut oz = -1;
    while oz <= 1 {
        let mut oy = -1;
        while oy <= 1 {
            let mut ox = -1;
            while ox <= 1 {
                out[k] = IVec3::new(ox, oy, oz);
                k += 1;
                ox += 1;
            }
            oy += 1;
        }
        oz += 1;
    }
    out
}

const OFFSETS2: [IVec2; 9] = offsets2();
const OFFSETS3: [IVec3; 27] = offsets3();

impl Space for Space2 {
    type Vector = DVec2;
    type Cell = IVec2;
    const DIM: usize = 2;
    const SPIKY2_NORM: f64 = 6.0 / std::f64::consts::PI;
    const SPIKY3_NORM: f64 = 10.0 / std::f64::consts::PI;
    const POLY6_NORM: f64 = 4.0 / std::f64::consts::PI;
    const NEIGHBOUR_OFFSETS: &'static [IVec2] = &OFFSETS2;
    const MAX_NEIGHBOURS: usize = 48;
    const MAX_VISITED: usize = 512;

    fn cell_of(p: DVec2, cell_size: f64) -> IVec2 {
        (p / cell_size).floor().as_ivec2()
    }

    fn cell_hash(cell: IVec2) -> u32 {
        (cell.x as u32)
            .wrapping_mul(HASH_PRIMES[0])
            .wrapping_add((cell.y as u32).wrapping_mul(HASH_PRIMES[1]))
    }

    fn coincident_direction(i: u32, j: u32) -> DVec2 {
        let t = hash_to_angle(pair_hash(i, j));
        DVec2::new(t.cos(), t.sin()) * pair_sign(i, j)
    }

    fn dot(a: DVec2, b: DVec2) -> f64 {
        a.dot(b)
    }

    fn splat(v: f64) -> DVec2 {
        DVec2::splat(v)
    }
}

impl Space for Space3 {
    type Vector = DVec3;
    type Cell = IVec3;
    const DIM: usize = 3;
    const SPIKY2_NORM: f64 = 15.0 / (2.0 * std::f64::consts::PI);
    const SPIKY3_NORM: f64 = 15.0 / std::f64::consts::PI;
    const POLY6_NORM: f64 = 315.0 / (64.0 * std::f64::consts::PI);
    const NEIGHBOUR_OFFSETS: &'static [IVec3] = &OFFSETS3;
    const MAX_NEIGHBOURS: usize = 160;
    const MAX_VISITED: usize = 2048;

    fn cell_of(p: DVec3, cell_size: f64) -> IVec3 {
        (p / cell_size).floor().as_ivec3()
    }

    fn cell_hash(cell: IVec3) -> u32 {
        (cell.x as u32)
            .wrapping_mul(HASH_PRIMES[0])
            .wrapping_add((cell.y as u32).wrapping_mul(HASH_PRIMES[1]))
            .wrapping_add((cell.z as u32).wrapping_mul(HASH_PRIMES[2]))
    }

    fn coincident_direction(i: u32, j: u32) -> DVec3 {
        // Uniform on the sphere: azimuth from one hash, cos(polar) from a second.
        let h1 = pair_hash(i, j);
        let h2 = pcg_hash(h1);
        let phi = hash_to_angle(h1);
        let cos_theta = h2 as f64 * (2.0 / 4_294_967_296.0) - 1.0;
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta) * pair_sign(i, j)
    }

    fn dot(a: DVec3, b: DVec3) -> f64 {
        a.dot(b)
    }

    fn splat(v: f64) -> DVec3 {
        DVec3::splat(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_follow_the_fixed_order() {
        assert_eq!(Space2::NEIGHBOUR_OFFSETS[0], IVec2::new(-1, -1));
        assert_eq!(Space2::NEIGHBOUR_OFFSETS[1], IVec2::new(0, -1));
        assert_eq!(Space2::NEIGHBOUR_OFFSETS[3], IVec2::new(-1, 0));
        assert_eq!(Space2::NEIGHBOUR_OFFSETS[8], IVec2::new(1, 1));
        assert_eq!(Space3::NEIGHBOUR_OFFSETS[0], IVec3::new(-1, -1, -1));
        assert_eq!(Space3::NEIGHBOUR_OFFSETS[1], IVec3::new(0, -1, -1));
        assert_eq!(Space3::NEIGHBOUR_OFFSETS[3], IVec3::new(-1, 0, -1));
        assert_eq!(Space3::NEIGHBOUR_OFFSETS[9], IVec3::new(-1, -1, 0));
        assert_eq!(Space3::NEIGHBOUR_OFFSETS[26], IVec3::new(1, 1, 1));
    }

    #[test]
    fn cells_floor_including_negative_and_borders() {
        assert_eq!(Space2::cell_of(DVec2::new(-0.5, 2.0), 2.0), IVec2::new(-1, 1));
        assert_eq!(Space2::cell_of(DVec2::new(-2.0, 0.0), 2.0), IVec2::new(-1, 0));
        assert_eq!(Space3::cell_of(DVec3::new(3.9, -4.0, -4.1), 2.0), IVec3::new(1, -2, -3));
    }

    #[test]
    fn cell_hash_wraps_with_the_primes() {
        assert_eq!(Space2::cell_hash(IVec2::new(1, 2)), 15823 + 2 * 9737333);
        let expected = (-1i32 as u32)
            .wrapping_mul(15823)
            .wrapping_add(9737333)
            .wrapping_add(3u32.wrapping_mul(440817757));
        assert_eq!(Space3::cell_hash(IVec3::new(-1, 1, 3)), expected);
    }

    #[test]
    fn coincident_directions_are_unit_and_antisymmetric() {
        for (i, j) in [(0, 1), (5, 3), (1000, 999_999), (7, 8)] {
            let a = Space2::coincident_direction(i, j);
            assert_eq!(a, -Space2::coincident_direction(j, i));
            assert!((a.length() - 1.0).abs() < 1e-12);
            let b = Space3::coincident_direction(i, j);
            assert_eq!(b, -Space3::coincident_direction(j, i));
            assert!((b.length() - 1.0).abs() < 1e-12);
        }
        assert_ne!(Space2::coincident_direction(0, 1), Space2::coincident_direction(0, 2));
    }
}
