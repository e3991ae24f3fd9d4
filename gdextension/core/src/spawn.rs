//! Deterministic particle spawning on grids inside axis-aligned boxes.

use rand_core::{Rng, SeedableRng};
use rand_pcg::Pcg32;

use glam::{DVec2, DVec3};

use crate::params::{WATER_SPACING_2D, WATER_SPACING_3D};
use crate::space::{Space, Space2, Space3};

/// The most particles a spawner makes (the top of a spawner's `particle_count` range, and the
/// limit of the CPU backend).
pub const MAX_SPAWN_COUNT: u64 = 4_194_304;

/// An axis-aligned box to fill with particles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Region<S: Space> {
    /// Lower corner.
    pub min: S::Vector,
    /// Upper corner.
    pub max: S::Vector,
}

impl<S: Space> Region<S> {
    /// Extent along `axis`, 0 for an inverted box.
    fn extent(&self, axis: usize) -> f64 {
        (self.max[axis] - self.min[axis]).max(0.0)
    }

    /// Area (2D) or volume (3D).
    fn measure(&self) -> f64 {
        (0..S::DIM).map(|axis| self.extent(axis)).product()
    }
}

/// How many particles to spawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Amount {
    /// This many in total, shared by the regions in proportion to their size;
    /// the rounding remainder goes one each to the first non-empty regions.
    Count(u32),
    /// A grid with this spacing (length) in every region, centred in it.
    Spacing(f64),
}

/// What to spawn.
#[derive(Clone, Debug, PartialEq)]
pub struct SpawnSpec<S: Space> {
    /// The boxes to fill.
    pub regions: Vec<Region<S>>,
    /// Particle count or spacing.
    pub amount: Amount,
    /// Velocity given to every particle.
    pub initial_velocity: S::Vector,
    /// Largest random offset per axis (length), uniform in `[-jitter, jitter]`.
    pub jitter: f64,
    /// Seed of the jitter: the same seed gives the same particles.
    pub seed: u64,
}

/// A spawner's settings besides its regions, as a user sets them (declared in
/// [`crate::params::table::SPAWNER_PARAMETERS`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpawnerParams<S: Space> {
    /// Total particles over all regions, used when `spacing` is 0.
    pub particle_count: u32,
    /// Grid spacing (length); above 0 it decides the count.
    pub spacing: f64,
    /// Velocity given to every particle.
    pub initial_velocity: S::Vector,
    /// Largest random offset per axis (length).
    pub jitter: f64,
    /// Seed of the jitter.
    pub random_seed: i64,
}

/// A new spawner in 2D: 3000 particles at the 2D presets' spacing, half a pixel of jitter.
impl Default for SpawnerParams<Space2> {
    fn default() -> Self {
        SpawnerParams {
            particle_count: 3000,
            spacing: WATER_SPACING_2D,
            initial_velocity: DVec2::ZERO,
            jitter: 0.5,
            random_seed: 1,
        }
    }
}

/// A new spawner in 3D: 10000 particles at the 3D presets' spacing, a tenth of it of jitter.
impl Default for SpawnerParams<Space3> {
    fn default() -> Self {
        SpawnerParams {
            particle_count: 10000,
            spacing: WATER_SPACING_3D,
            initial_velocity: DVec3::ZERO,
            jitter: 0.1 * WATER_SPACING_3D,
            random_seed: 1,
        }
    }
}

impl<S: Space> SpawnerParams<S> {
    /// These settings validated: out-of-range values clamped, a non-finite spacing, jitter or
    /// velocity taken as 0 (a spacing of 0 spawns `particle_count`, or at the default spacing).
    pub fn validated(&self) -> (Self, Vec<crate::params::Issue>) {
        let zero = SpawnerParams {
            spacing: 0.0,
            jitter: 0.0,
            initial_velocity: S::Vector::default(),
            ..*self
        };
        self.validated_against(&zero)
    }

    /// What to spawn in `regions`: a grid at `spacing` when it is above 0, else `particle_count`
    /// particles, else a grid at `default_spacing` (the parameters' `particle_spacing`).
    pub fn spec(&self, regions: Vec<Region<S>>, default_spacing: f64) -> SpawnSpec<S> {
        let amount = if self.spacing > 0.0 {
            Amount::Spacing(self.spacing)
        } else if self.particle_count > 0 {
            Amount::Count(self.particle_count)
        } else {
            Amount::Spacing(default_spacing)
        };
        SpawnSpec {
            regions,
            amount,
            initial_velocity: self.initial_velocity,
            jitter: self.jitter,
            seed: self.random_seed as u64,
        }
    }
}

/// Initial particle state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SpawnData<S: Space> {
    /// Positions (length).
    pub positions: Vec<S::Vector>,
    /// Velocities (length / time).
    pub velocities: Vec<S::Vector>,
}

/// A regular grid of `counts[axis]` cells over a region, points at the
/// cell centres (or at `spacing` steps from `first`).
struct Grid<S: Space> {
    first: S::Vector,
    step: S::Vector,
    counts: [usize; 3],
}

impl<S: Space> Grid<S> {
    /// Up to `limit` grid points in row-major order (x fastest).
    fn points(&self, limit: usize, out: &mut Vec<S::Vector>) {
        let total: usize = self.counts[..S::DIM].iter().product();
        for index in 0..total.min(limit) {
            let mut rest = index;
            let mut p = self.first;
            for axis in 0..S::DIM {
                let k = rest % self.counts[axis];
                rest /= self.counts[axis];
                p[axis] += self.step[axis] * k as f64;
            }
            out.push(p);
        }
    }
}

/// A near-square grid with at least `n` cells filling `region`.
fn count_grid<S: Space>(region: &Region<S>, n: usize) -> Grid<S> {
    let side = (region.measure() / n as f64).powf(1.0 / S::DIM as f64);
    let mut counts = [1; 3];
    let mut product = 1;
    for (axis, count) in counts.iter_mut().enumerate().take(S::DIM - 1) {
        // Never more cells on an axis than points left to place on it.
        *count = ((region.extent(axis) / side).round() as usize).clamp(1, (n / product).max(1));
        product *= *count;
    }
    counts[S::DIM - 1] = n.div_ceil(product);
    let mut step = S::splat(0.0);
    let mut first = region.min;
    for axis in 0..S::DIM {
        step[axis] = region.extent(axis) / counts[axis] as f64;
        first[axis] += 0.5 * step[axis];
    }
    Grid { first, step, counts }
}

/// A grid of the given spacing centred in `region`.
fn spacing_grid<S: Space>(region: &Region<S>, spacing: f64) -> Grid<S> {
    let mut counts = [1; 3];
    let mut first = region.min;
    for axis in 0..S::DIM {
        let extent = region.extent(axis);
        // The epsilon keeps exact multiples (100 / 5) from flooring to one less.
        let c = (extent / spacing + 1e-9).floor() as usize;
        counts[axis] = c;
        first[axis] += 0.5 * (extent - c.saturating_sub(1) as f64 * spacing);
    }
    Grid {
        first,
        step: S::splat(spacing),
        counts,
    }
}

impl<S: Space> SpawnSpec<S> {
    /// How many particles [`Self::spawn`] makes, without making them (saturating), so that a
    /// caller can refuse a spec that would not fit in memory before allocating it.
    pub fn count(&self) -> u64 {
        match self.amount {
            Amount::Count(total) => self.shares(total as usize).iter().map(|&n| n as u64).sum(),
            Amount::Spacing(spacing) if !(spacing.is_finite() && spacing > 0.0) => 0,
            Amount::Spacing(spacing) => self
                .regions
                .iter()
                .map(|r| {
                    let grid = spacing_grid(r, spacing);
                    grid.counts[..S::DIM]
                        .iter()
                        .fold(1u64, |acc, &c| acc.saturating_mul(c as u64))
                })
                .fold(0u64, u64::saturating_add),
        }
    }

    /// Generates the particles: regions in order, grid points row-major,
    /// then the jitter drawn per point and axis from `Pcg32(seed)`.
    pub fn spawn(&self) -> SpawnData<S> {
        let mut positions = Vec::new();
        match self.amount {
            Amount::Count(total) => {
                for (region, n) in self.regions.iter().zip(self.shares(total as usize)) {
                    if n > 0 {
                        count_grid(region, n).points(n, &mut positions);
                    }
                }
            }
            Amount::Spacing(spacing) if spacing.is_finite() && spacing > 0.0 => {
                for region in &self.regions {
                    spacing_grid(region, spacing).points(usize::MAX, &mut positions);
                }
            }
            Amount::Spacing(_) => {}
        }
        if self.jitter > 0.0 {
            let mut rng = Pcg32::seed_from_u64(self.seed);
            for p in &mut positions {
                for axis in 0..S::DIM {
                    let unit = rng.next_u32() as f64 / 4_294_967_296.0;
                    p[axis] += self.jitter * (2.0 * unit - 1.0);
                }
            }
        }
        let velocities = vec![self.initial_velocity; positions.len()];
        SpawnData { positions, velocities }
    }

    /// Splits `total` over the regions by size.
    fn shares(&self, total: usize) -> Vec<usize> {
        let mut measures: Vec<f64> = self.regions.iter().map(Region::measure).collect();
        let mut sum: f64 = measures.iter().sum();
        if sum <= 0.0 {
            // Only points or lines: share equally (a point region stacks its particles there).
            measures.fill(1.0);
            sum = measures.len() as f64;
        }
        if sum <= 0.0 {
            return Vec::new();
        }
        let mut shares: Vec<usize> = measures
            .iter()
            .map(|m| (total as f64 * m / sum).floor() as usize)
            .collect();
        let mut remainder = total.saturating_sub(shares.iter().sum());
        // Every non-empty region lost less than one point to the floor, so one
        // pass over them places the whole remainder.
        for (share, &m) in shares.iter_mut().zip(&measures) {
            if remainder == 0 {
                break;
            }
            if m > 0.0 {
                *share += 1;
                remainder -= 1;
            }
        }
        shares
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{Space2, Space3};
    use glam::{DVec2, DVec3};

    fn tank_spec(amount: Amount, jitter: f64, seed: u64) -> SpawnSpec<Space2> {
        SpawnSpec {
            regions: vec![
                Region {
                    min: DVec2::new(10.0, 20.0),
                    max: DVec2::new(110.0, 220.0),
                },
                Region {
                    min: DVec2::new(-50.0, -50.0),
                    max: DVec2::new(0.0, 0.0),
                },
            ],
            amount,
            initial_velocity: DVec2::new(1.0, -2.0),
            jitter,
            seed,
        }
    }

    fn inside(regions: &[Region<Space2>], p: DVec2, margin: f64) -> bool {
        regions.iter().any(|r| {
            p.x >= r.min.x - margin && p.x <= r.max.x + margin && p.y >= r.min.y - margin && p.y <= r.max.y + margin
        })
    }

    #[test]
    fn counts_are_exact_and_shared_by_area() {
        for n in [0, 1, 2, 7, 1000, 1001] {
            let data = tank_spec(Amount::Count(n), 0.0, 1).spawn();
            assert_eq!(data.positions.len(), n as usize);
            assert_eq!(data.velocities.len(), n as usize);
        }
        // Areas 20000 and 2500: 1001 * 8/9 = 889.8 -> 889 + remainder 1.
        let data = tank_spec(Amount::Count(1001), 0.0, 1).spawn();
        let first = data.positions.iter().filter(|p| p.x >= 10.0).count();
        assert_eq!(first, 890);
        assert!(data.velocities.iter().all(|&v| v == DVec2::new(1.0, -2.0)));
    }

    #[test]
    fn count_grid_is_near_square_row_major_at_cell_centres() {
        let spec = SpawnSpec::<Space2> {
            regions: vec![Region {
                min: DVec2::ZERO,
                max: DVec2::new(40.0, 20.0),
            }],
            amount: Amount::Count(8),
            initial_velocity: DVec2::ZERO,
            jitter: 0.0,
            seed: 0,
        };
        let p = spec.spawn().positions;
        // nx = round(sqrt(8 * 2)) = 4, ny = 2, cells 10 x 10.
        assert_eq!(p[0], DVec2::new(5.0, 5.0));
        assert_eq!(p[1], DVec2::new(15.0, 5.0));
        assert_eq!(p[4], DVec2::new(5.0, 15.0));
        assert_eq!(p[7], DVec2::new(35.0, 15.0));
    }

    #[test]
    fn spacing_grid_is_centred() {
        let data = SpawnSpec::<Space3> {
            regions: vec![Region {
                min: DVec3::ZERO,
                max: DVec3::new(10.0, 5.0, 7.0),
            }],
            amount: Amount::Spacing(2.5),
            initial_velocity: DVec3::ZERO,
            jitter: 0.0,
            seed: 0,
        }
        .spawn();
        // 4 x 2 x 2 points.
        assert_eq!(data.positions.len(), 16);
        assert_eq!(data.positions[0], DVec3::new(1.25, 1.25, 2.25));
        assert_eq!(data.positions[15], DVec3::new(8.75, 3.75, 4.75));
    }

    #[test]
    fn reproducible_per_seed_and_inside_regions() {
        let jitter = 1.5;
        for amount in [Amount::Count(500), Amount::Spacing(4.0)] {
            let a = tank_spec(amount, jitter, 42).spawn();
            let b = tank_spec(amount, jitter, 42).spawn();
            let c = tank_spec(amount, jitter, 43).spawn();
            assert_eq!(a, b);
            assert_eq!(a.positions.len(), c.positions.len());
            assert_ne!(a.positions, c.positions);
            let regions = tank_spec(amount, jitter, 42).regions;
            assert!(a.positions.iter().all(|&p| inside(&regions, p, jitter)));
            let plain = tank_spec(amount, 0.0, 42).spawn();
            assert!(plain.positions.iter().all(|&p| inside(&regions, p, 0.0)));
        }
    }

    #[test]
    fn count_predicts_the_spawn() {
        for amount in [
            Amount::Count(0),
            Amount::Count(1),
            Amount::Count(777),
            Amount::Spacing(6.4),
            Amount::Spacing(3.0),
        ] {
            let spec = tank_spec(amount, 0.5, 3);
            assert_eq!(spec.count(), spec.spawn().positions.len() as u64, "{amount:?}");
        }
        let huge = tank_spec(Amount::Spacing(1e-6), 0.0, 1);
        assert!(
            huge.count() > 1_000_000_000_000,
            "a count far too large to spawn is still computed"
        );
    }

    #[test]
    fn empty_inputs_give_empty_data() {
        let mut spec = tank_spec(Amount::Count(100), 1.0, 0);
        spec.regions.clear();
        assert!(spec.spawn().positions.is_empty());
        spec.amount = Amount::Spacing(0.0);
        assert!(spec.spawn().positions.is_empty());
        assert_eq!(spec.count(), 0);
    }

    #[test]
    fn degenerate_regions_stack_or_line_up_their_particles() {
        let mut spec = tank_spec(Amount::Count(100), 0.0, 0);
        spec.regions = vec![Region {
            min: DVec2::new(5.0, 5.0),
            max: DVec2::new(5.0, 5.0),
        }];
        let data = spec.spawn();
        assert_eq!(data.positions.len(), 100);
        assert!(
            data.positions.iter().all(|&p| p == DVec2::new(5.0, 5.0)),
            "a point region stacks them"
        );
        spec.regions = vec![Region {
            min: DVec2::new(5.0, 5.0),
            max: DVec2::new(5.0, 50.0),
        }];
        let data = spec.spawn();
        assert_eq!(data.positions.len(), 100);
        assert!(
            data.positions.iter().all(|p| p.x == 5.0 && (5.0..=50.0).contains(&p.y)),
            "a line region lines them up"
        );
        for spacing in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            spec.amount = Amount::Spacing(spacing);
            assert!(spec.spawn().positions.is_empty(), "spacing {spacing}");
            assert_eq!(spec.count(), 0);
        }
        spec.amount = Amount::Count(0);
        assert_eq!(spec.spawn(), SpawnData::default());
    }

    #[test]
    fn thin_regions_do_not_overflow_one_axis() {
        let spec = SpawnSpec::<Space2> {
            regions: vec![Region {
                min: DVec2::ZERO,
                max: DVec2::new(1000.0, 1.0),
            }],
            amount: Amount::Count(3),
            initial_velocity: DVec2::ZERO,
            jitter: 0.0,
            seed: 0,
        };
        let p = spec.spawn().positions;
        assert_eq!(p.len(), 3);
        assert!(p.iter().all(|q| q.x > 0.0 && q.x < 1000.0 && q.y == 0.5));
        assert!((p[2].x - p[0].x) > 600.0, "spread over the whole length: {p:?}");
    }
}
