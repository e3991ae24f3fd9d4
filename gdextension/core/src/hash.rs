//! Neighbour search: the spatial hash the GPU replicates exactly, and a brute
//! force reference, behind one iteration API ([`Neighbours`]).
//!
//! Contract (shared with the GPU):
//! * cell = `floor(p / h)` per axis as i32, hash = [`Space::cell_hash`] with
//!   [`HASH_PRIMES`], key = `hash & (table_size(n) - 1)`;
//! * entries `(key, id)` sorted ascending by key, then id; `cell_start[key]` is
//!   the first sorted entry with that key, or [`EMPTY`];
//! * the query for particle `i` visits the cells of
//!   [`Space::NEIGHBOUR_OFFSETS`] in order, walks each key's run of entries,
//!   skips entries whose own cell is not the visited cell (so hash collisions
//!   never count a particle twice) and reports `j` (including `i` itself) when
//!   `|p_j - p_i|² < h²`. Sums are accumulated in exactly this order.
//! * a query walks at most [`Space::MAX_VISITED`] entries (skipped ones included) and
//!   leaves the rest out: one cell holding thousands of particles stays a bounded walk.
//!
//! The GPU files cells by this hash, or, where the tank's grid of cells fits
//! the table, by their row-major index in that grid: no collisions, and each
//! row of three cells one run. Within a cell the entries stay in id order, so
//! both visit a particle's neighbours in the order above (only a predicted
//! position more than a cell outside the tank, whose cell the grid clamps, is
//! visited in another order).

use rayon::prelude::*;

use crate::space::Space;
pub use crate::space::HASH_PRIMES;

/// `cell_start` value of a key that no particle has.
pub const EMPTY: u32 = u32::MAX;

/// Hash table size for `n` particles: the smallest power of two `>= max(2n, 1)`.
pub fn table_size(n: usize) -> u32 {
    (2 * n).max(1).next_power_of_two() as u32
}

/// Most particles brute force searches: each of its passes visits every particle for every
/// particle: N² = 4.3e9 visits at this N, twice what the hash's capped walks
/// ([`Space::MAX_VISITED`]) visit at a million particles in 3D, where uncapped they would be
/// 1e12. It keeps the baseline's range of the benchmarks; a simulation with more particles
/// searches with the hash.
pub const MAX_BRUTE_FORCE_PARTICLES: usize = 65536;

/// How neighbours are found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NeighbourSearch {
    /// The spatial hash (the GPU's method), O(n) per step.
    #[default]
    Hash,
    /// Every particle in id order, O(n²); the reference the hash is tested against.
    BruteForce,
}

/// A spatial hash built over one set of positions.
#[derive(Clone, Debug)]
pub struct SpatialHash<S: Space> {
    cell_size: f64,
    mask: u32,
    /// The cell of each particle, by id.
    cells: Vec<S::Cell>,
    /// `(key, id)` sorted ascending.
    entries: Vec<(u32, u32)>,
    cell_start: Vec<u32>,
}

// Manual so that `S` itself need not be `Default`.
impl<S: Space> Default for SpatialHash<S> {
    fn default() -> Self {
        Self {
            cell_size: 0.0,
            mask: 0,
            cells: Vec::new(),
            entries: Vec::new(),
            cell_start: Vec::new(),
        }
    }
}

impl<S: Space> SpatialHash<S> {
    /// Builds the hash over `positions` with cells of edge `cell_size`
    /// (the smoothing radius), reusing this hash's buffers.
    pub fn build(&mut self, positions: &[S::Vector], cell_size: f64) {
        let size = table_size(positions.len());
        self.cell_size = cell_size;
        self.mask = size - 1;
        let mask = self.mask;
        positions
            .par_iter()
            .map(|&p| S::cell_of(p, cell_size))
            .collect_into_vec(&mut self.cells);
        self.cells
            .par_iter()
            .enumerate()
            .map(|(id, &c)| (S::cell_hash(c) & mask, id as u32))
            .collect_into_vec(&mut self.entries);
        // (key, id) pairs are unique, so an unstable sort is still deterministic.
        self.entries.par_sort_unstable();
        self.cell_start.clear();
        self.cell_start.resize(size as usize, EMPTY);
        let mut previous = None;
        for (index, &(key, _)) in self.entries.iter().enumerate() {
            if previous != Some(key) {
                self.cell_start[key as usize] = index as u32;
                previous = Some(key);
            }
        }
    }

    /// The table key of a cell.
    pub fn key(&self, cell: S::Cell) -> u32 {
        S::cell_hash(cell) & self.mask
    }

    /// The sorted `(key, id)` entries.
    pub fn entries(&self) -> &[(u32, u32)] {
        &self.entries
    }

    /// First sorted entry of each key, or [`EMPTY`].
    pub fn cell_start(&self) -> &[u32] {
        &self.cell_start
    }

    /// Calls `f(j, p_j - p_i, |p_j - p_i|²)` for every `j` (including `i`)
    /// within the cell size of particle `i`, in the contract order, among the first
    /// [`Space::MAX_VISITED`] entries walked; true when the walk stopped there.
    /// `positions` must be the ones the hash was built on.
    pub fn for_each_neighbour(
        &self,
        positions: &[S::Vector],
        i: usize,
        mut f: impl FnMut(usize, S::Vector, f64),
    ) -> bool {
        let pi = positions[i];
        let h2 = self.cell_size * self.cell_size;
        let home = self.cells[i];
        let mut visited = 0usize;
        for &offset in S::NEIGHBOUR_OFFSETS {
            let cell = home + offset;
            let key = self.key(cell);
            let start = self.cell_start[key as usize];
            if start == EMPTY {
                continue;
            }
            for &(entry_key, id) in &self.entries[start as usize..] {
                if entry_key != key {
                    break;
                }
                if visited == S::MAX_VISITED {
                    return true;
                }
                visited += 1;
                let j = id as usize;
                if self.cells[j] != cell {
                    continue;
                }
                let offset = positions[j] - pi;
                let d2 = S::dot(offset, offset);
                if d2 < h2 {
                    f(j, offset, d2);
                }
            }
        }
        false
    }
}

/// Neighbour iteration with a selectable [`NeighbourSearch`].
#[derive(Clone, Debug)]
pub struct Neighbours<S: Space> {
    search: NeighbourSearch,
    radius: f64,
    hash: SpatialHash<S>,
}

impl<S: Space> Neighbours<S> {
    /// An empty neighbour structure using `search`.
    pub fn new(search: NeighbourSearch) -> Self {
        Self {
            search,
            radius: 0.0,
            hash: SpatialHash::default(),
        }
    }

    /// The search method.
    pub fn search(&self) -> NeighbourSearch {
        self.search
    }

    /// Switches the search method; takes effect at the next [`Self::build`].
    pub fn set_search(&mut self, search: NeighbourSearch) {
        self.search = search;
    }

    /// The spatial hash of the last build (empty in brute-force mode).
    pub fn hash(&self) -> &SpatialHash<S> {
        &self.hash
    }

    /// Prepares queries over `positions` with interaction radius `radius`.
    pub fn build(&mut self, positions: &[S::Vector], radius: f64) {
        self.radius = radius;
        if self.search == NeighbourSearch::Hash {
            self.hash.build(positions, radius);
        }
    }

    /// Calls `f(j, p_j - p_i, |p_j - p_i|²)` for every `j` (including `i`)
    /// with `|p_j - p_i|² < radius²`: in the hash contract order (at most
    /// [`Space::MAX_VISITED`] entries walked; true when the walk stopped there), or in id
    /// order for brute force. `positions` must be the ones last built on.
    pub fn for_each(&self, positions: &[S::Vector], i: usize, mut f: impl FnMut(usize, S::Vector, f64)) -> bool {
        match self.search {
            NeighbourSearch::Hash => self.hash.for_each_neighbour(positions, i, f),
            NeighbourSearch::BruteForce => {
                let pi = positions[i];
                let r2 = self.radius * self.radius;
                for (j, &pj) in positions.iter().enumerate() {
                    let offset = pj - pi;
                    let d2 = S::dot(offset, offset);
                    if d2 < r2 {
                        f(j, offset, d2);
                    }
                }
                false
            }
        }
    }
}

#[cfg(test)]
mod tests {
    /// A list holds the query's neighbours in its order, and a particle with more than fit
    /// keeps the first `MAX_NEIGHBOURS` and is counted.
    #[test]
    fn neighbour_lists_keep_the_query_order_and_count_overflows() {
        use crate::space::Space2;
        use glam::DVec2;
        let mut positions: Vec<DVec2> = (0..10).map(|i| DVec2::new(i as f64 * 0.3, 0.0)).collect();
        positions.extend((0..Space2::MAX_NEIGHBOURS + 5).map(|_| DVec2::new(50.0, 50.0)));
        let mut neighbours = Neighbours::<Space2>::new(NeighbourSearch::Hash);
        neighbours.build(&positions, 1.0);
        let mut lists = NeighbourLists::default();
        let overflows = lists.build(&neighbours, &positions);
        assert_eq!(
            overflows,
            (Space2::MAX_NEIGHBOURS + 5) as u32,
            "every particle of the pile"
        );
        for i in [0, 4, 10] {
            let mut queried = Vec::new();
            neighbours.for_each(&positions, i, |j, _, _| queried.push(j));
            queried.truncate(Space2::MAX_NEIGHBOURS);
            let mut listed = Vec::new();
            lists.for_each::<Space2>(&positions, i, 1.0, |j, _, _| listed.push(j));
            assert_eq!(listed, queried, "particle {i}");
        }
    }

    use super::*;
    use crate::space::{Space2, Space3};
    use glam::DVec2;
    use rand_core::{Rng, SeedableRng};
    use rand_pcg::Pcg32;

    fn uniform(rng: &mut Pcg32, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (rng.next_u32() as f64 / 4_294_967_296.0)
    }

    /// Random points in [-5h, 5h]^DIM, a share of them snapped to exact
    /// multiples of h (cell borders, negative ones too), and some duplicates.
    fn cloud<S: Space>(seed: u64, n: usize, h: f64) -> Vec<S::Vector> {
        let mut rng = Pcg32::seed_from_u64(seed);
        let mut points: Vec<S::Vector> = Vec::with_capacity(n);
        for k in 0..n {
            let mut p = S::splat(0.0);
            for axis in 0..S::DIM {
                p[axis] = uniform(&mut rng, -5.0 * h, 5.0 * h);
                if k % 3 == 0 {
                    p[axis] = (p[axis] / h).round() * h;
                }
            }
            if k % 10 == 9 {
                p = points[k / 2];
            }
            points.push(p);
        }
        points
    }

    fn neighbour_sets<S: Space>(points: &[S::Vector], h: f64, search: NeighbourSearch) -> Vec<Vec<usize>> {
        let mut n = Neighbours::<S>::new(search);
        n.build(points, h);
        (0..points.len())
            .map(|i| {
                let mut set = Vec::new();
                n.for_each(points, i, |j, _, _| set.push(j));
                set.sort_unstable();
                set
            })
            .collect()
    }

    fn check_hash_matches_brute_force<S: Space>() {
        for (seed, n, h) in [(1, 400, 1.0), (2, 1000, 0.5), (3, 50, 2.0), (4, 1, 1.0)] {
            let points = cloud::<S>(seed, n, h);
            let hashed = neighbour_sets::<S>(&points, h, NeighbourSearch::Hash);
            let brute = neighbour_sets::<S>(&points, h, NeighbourSearch::BruteForce);
            for i in 0..n {
                assert_eq!(hashed[i], brute[i], "{}D seed {seed} particle {i}", S::DIM);
                // A set with no repeats: collisions must not double count.
                assert!(hashed[i].windows(2).all(|w| w[0] < w[1]));
                assert!(hashed[i].contains(&i));
            }
        }
    }

    #[test]
    fn hash_matches_brute_force_2d() {
        check_hash_matches_brute_force::<Space2>();
    }

    #[test]
    fn hash_matches_brute_force_3d() {
        check_hash_matches_brute_force::<Space3>();
    }

    /// A square (cubic) lattice of `side` points per axis at `spacing`.
    fn lattice<S: Space>(side: usize, spacing: f64) -> Vec<S::Vector> {
        (0..side.pow(S::DIM as u32))
            .map(|k| {
                let mut p = S::splat(0.0);
                for axis in 0..S::DIM {
                    p[axis] = ((k / side.pow(axis as u32)) % side) as f64 * spacing;
                }
                p
            })
            .collect()
    }

    /// The most entries a walk over the cells visits: the particles of the 3^DIM cells around
    /// the busiest.
    fn longest_walk<S: Space>(points: &[S::Vector], h: f64) -> usize {
        let cells: Vec<S::Cell> = points.iter().map(|&p| S::cell_of(p, h)).collect();
        cells
            .iter()
            .map(|&home| {
                let around: Vec<S::Cell> = S::NEIGHBOUR_OFFSETS.iter().map(|&o| home + o).collect();
                cells.iter().filter(|c| around.contains(c)).count()
            })
            .max()
            .unwrap_or(0)
    }

    /// A lattice compressed until the first neighbour list overflows (MAX_NEIGHBOURS within h)
    /// still walks fewer than MAX_VISITED entries: the cap changes nothing a list keeps, so it
    /// costs no accuracy before the lists overflow (printed: the walk's share of the cap there).
    fn check_the_cap_binds_only_past_list_overflow<S: Space>(side: usize) {
        let h = 1.0;
        let mut spacing = h / 2.0;
        let mut lists = NeighbourLists::default();
        loop {
            let points = lattice::<S>(side, spacing);
            let mut hashed = Neighbours::<S>::new(NeighbourSearch::Hash);
            hashed.build(&points, h);
            let mut capped = false;
            for i in 0..points.len() {
                capped |= hashed.for_each(&points, i, |_, _, _| {});
            }
            assert!(
                !capped,
                "{}D spacing {spacing}: no walk capped before the lists overflow",
                S::DIM
            );
            if lists.build(&hashed, &points) > 0 {
                let walk = longest_walk::<S>(&points, h);
                assert!(walk < S::MAX_VISITED);
                println!(
                    "{}D: lists overflow at h / spacing {:.2}, the longest walk {walk} of {} ({:.0}%)",
                    S::DIM,
                    h / spacing,
                    S::MAX_VISITED,
                    100.0 * walk as f64 / S::MAX_VISITED as f64
                );
                return;
            }
            spacing *= 0.97;
        }
    }

    #[test]
    fn the_visit_cap_binds_only_past_list_overflow() {
        check_the_cap_binds_only_past_list_overflow::<Space2>(24);
        check_the_cap_binds_only_past_list_overflow::<Space3>(12);
    }

    /// Thousands of particles at one point (a zero-size spawn region): each walk stops at
    /// MAX_VISITED entries, so a step's work is N MAX_VISITED, not N², and every particle is
    /// counted as an overflow.
    fn check_a_pile_is_walked_in_bounded_work<S: Space>() {
        let points = vec![S::splat(3.5); 10_000];
        let mut hashed = Neighbours::<S>::new(NeighbourSearch::Hash);
        hashed.build(&points, 1.0);
        for i in [0, 4999, 9999] {
            let mut seen = 0;
            assert!(hashed.for_each(&points, i, |_, _, _| seen += 1), "the walk is capped");
            assert_eq!(seen, S::MAX_VISITED, "{}D particle {i}: neighbours seen", S::DIM);
        }
        let mut lists = NeighbourLists::default();
        assert_eq!(lists.build(&hashed, &points), 10_000, "every capped walk counts");
    }

    #[test]
    fn a_pile_is_walked_in_bounded_work() {
        check_a_pile_is_walked_in_bounded_work::<Space2>();
        check_a_pile_is_walked_in_bounded_work::<Space3>();
    }

    #[test]
    fn table_size_is_the_next_power_of_two_of_twice_n() {
        assert_eq!(table_size(0), 1);
        assert_eq!(table_size(1), 2);
        assert_eq!(table_size(3), 8);
        assert_eq!(table_size(4), 8);
        assert_eq!(table_size(1000), 2048);
    }

    #[test]
    fn build_sorts_entries_and_marks_cell_starts() {
        let points = cloud::<Space3>(9, 300, 1.0);
        let mut hash = SpatialHash::<Space3>::default();
        hash.build(&points, 1.0);
        assert!(hash.entries().windows(2).all(|w| w[0] < w[1]));
        for (key, &start) in hash.cell_start().iter().enumerate() {
            let first = hash.entries().iter().position(|e| e.0 == key as u32);
            assert_eq!(first.map_or(EMPTY, |s| s as u32), start);
        }
        for (id, p) in points.iter().enumerate() {
            let key = hash.key(Space3::cell_of(*p, 1.0));
            assert!(hash.entries().contains(&(key, id as u32)));
        }
    }

    #[test]
    fn collisions_are_filtered_by_cell() {
        // Two particles far apart whose cells share a key in the 4-slot table
        // must not see each other.
        let h = 1.0;
        let a = DVec2::new(0.5, 0.5);
        let far = (1..100)
            .map(|k| DVec2::new(0.5 + 2.0 * k as f64, 0.5))
            .find(|&b| (Space2::cell_hash(Space2::cell_of(a, h)) ^ Space2::cell_hash(Space2::cell_of(b, h))) & 3 == 0)
            .expect("some cell collides in a 4-slot table");
        let points = [a, far];
        let sets = neighbour_sets::<Space2>(&points, h, NeighbourSearch::Hash);
        assert_eq!(sets, vec![vec![0], vec![1]]);
    }
}

/// Each particle's neighbours as found by one [`Neighbours`] query, kept for the later passes
/// of the same step (they walk a short list instead of the cells, as the GPU does). A list
/// holds every `j` (the particle itself included) within the radius at the positions it was
/// built on, in the query's order, the first [`Space::MAX_NEIGHBOURS`] of them.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    /// `max` slots per particle.
    entries: Vec<u32>,
    counts: Vec<u32>,
    max: usize,
}

impl NeighbourLists {
    /// Lists the neighbours of every particle of `positions` (the positions `neighbours` was
    /// built on). Returns how many particles had more than fit, or whose walk over the cells
    /// reached [`Space::MAX_VISITED`] (their extra neighbours are left out).
    pub fn build<S: Space>(&mut self, neighbours: &Neighbours<S>, positions: &[S::Vector]) -> u32 {
        let max = S::MAX_NEIGHBOURS;
        self.max = max;
        self.entries.resize(positions.len() * max, 0);
        self.counts.resize(positions.len(), 0);
        self.entries
            .par_chunks_mut(max)
            .zip(self.counts.par_iter_mut())
            .enumerate()
            .map(|(i, (slots, count))| {
                let mut found = 0usize;
                let capped = neighbours.for_each(positions, i, |j, _, _| {
                    if found < max {
                        slots[found] = j as u32;
                    }
                    found += 1;
                });
                *count = found.min(max) as u32;
                u32::from(found > max || capped)
            })
            .sum()
    }

    /// Calls `f(j, p_j - p_i, |p_j - p_i|²)` for every listed neighbour `j` of `i` (itself
    /// included) still within `radius` at `positions`, in list order.
    pub fn for_each<S: Space>(
        &self,
        positions: &[S::Vector],
        i: usize,
        radius: f64,
        mut f: impl FnMut(usize, S::Vector, f64),
    ) {
        let pi = positions[i];
        let r2 = radius * radius;
        let start = i * self.max;
        for &j in &self.entries[start..start + self.counts[i] as usize] {
            let offset = positions[j as usize] - pi;
            let d2 = S::dot(offset, offset);
            if d2 < r2 {
                f(j as usize, offset, d2);
            }
        }
    }
}
