//! Which particles are alive in a simulation whose count changes: a fixed allocation (the
//! budget), the live particles packed at its front, each with an id that stays with it, and the
//! counts that add up (spawned + added - dropped - removed = live).
//!
//! The GPU keeps the same contract without a readback: a removed particle gets a cell key past
//! the last cell, so the counting sort that runs each step puts it after the live ones, and the
//! step writes the state back in the sorted order (packed); a new particle takes the slot an
//! atomic counter gives it, or is dropped when the budget is full. Here the live particles are
//! kept in id order, which is the order the GPU's sort gives each cell's particles, so both
//! visit neighbours in the same order.

/// The live particles' ids and the counts of a simulation with a budget.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Population {
    /// Each live particle's id, by slot (ascending: new ids are larger than every earlier one).
    ids: Vec<u32>,
    /// The id the next particle gets.
    next_id: u32,
    /// The most live particles (the allocation).
    capacity: usize,
    /// Counts since the start.
    counts: PopulationCounts,
}

/// What came and went since the start; `spawned + added - dropped - removed` is the live count.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PopulationCounts {
    /// Particles the spawner made.
    pub spawned: u64,
    /// Particles asked for after the start (emitted or added by a script).
    pub added: u64,
    /// Of those, the ones that found no room in the budget.
    pub dropped: u64,
    /// Particles removed (drained, expired or removed by a script).
    pub removed: u64,
}

impl PopulationCounts {
    /// The live count these counts give.
    pub fn live(&self) -> u64 {
        self.spawned + self.added - self.dropped - self.removed
    }
}

impl Population {
    /// `spawned` particles (ids 0 to `spawned - 1`) in a budget of `capacity` (at least
    /// `spawned`: the caller sizes the budget).
    pub fn new(spawned: usize, capacity: usize) -> Self {
        assert!(
            spawned <= capacity,
            "{spawned} particles spawned in a budget of {capacity}"
        );
        Population {
            ids: (0..spawned as u32).collect(),
            next_id: spawned as u32,
            capacity,
            counts: PopulationCounts {
                spawned: spawned as u64,
                ..PopulationCounts::default()
            },
        }
    }

    /// A population restored from a saved state: `ids` live (ascending, each below `next_id`)
    /// with the counts since the start that give their number, in a budget of `capacity`.
    /// Refused, naming what is wrong, when the parts do not fit together.
    pub fn restore(ids: Vec<u32>, next_id: u32, capacity: usize, counts: PopulationCounts) -> Result<Self, String> {
        if ids.len() > capacity {
            return Err(format!(
                "{} particles do not fit the budget of {capacity} (max_particles)",
                ids.len()
            ));
        }
        if let Some(i) = ids.windows(2).position(|w| w[0] >= w[1]) {
            return Err(format!(
                "ids[{}] = {} does not follow ids[{i}] = {}: ids ascend, each once",
                i + 1,
                ids[i + 1],
                ids[i]
            ));
        }
        if let Some(&last) = ids.last() {
            if last >= next_id {
                return Err(format!("ids end at {last}, not below next_id = {next_id}"));
            }
        }
        let given = counts.spawned + counts.added;
        if counts.dropped > counts.added || counts.dropped + counts.removed > given {
            return Err(format!(
                "the counts contradict each other (spawned {}, added {}, dropped {}, removed {})",
                counts.spawned, counts.added, counts.dropped, counts.removed
            ));
        }
        if counts.live() != ids.len() as u64 {
            return Err(format!(
                "the counts give {} live particles (spawned + added - dropped - removed), the state holds {}",
                counts.live(),
                ids.len()
            ));
        }
        Ok(Population {
            ids,
            next_id,
            capacity,
            counts,
        })
    }

    /// The id the next particle gets.
    pub fn next_id(&self) -> u32 {
        self.next_id
    }

    /// Live particles.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether no particle is alive.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// The budget.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Free slots.
    pub fn room(&self) -> usize {
        self.capacity - self.ids.len()
    }

    /// Each live particle's id, by slot.
    pub fn ids(&self) -> &[u32] {
        &self.ids
    }

    /// Counts since the start.
    pub fn counts(&self) -> PopulationCounts {
        self.counts
    }

    /// Asks for `requested` new particles: every one of them takes an id (a dropped one's is
    /// not given again, as on the GPU, where ids are handed out before room is known) and the
    /// first that fit the budget get slots after the live ones. Returns how many fit.
    pub fn append(&mut self, requested: usize) -> usize {
        self.append_kept(&vec![true; requested]).iter().filter(|&&t| t).count()
    }

    /// Appends the candidates `keep` marks, as many as there is room for, in order; each
    /// candidate takes the next id whether it is kept or not (as on the GPU, whose append pass
    /// gives the k-th of a batch its first id + k). Returns which were taken; the others are
    /// counted as dropped.
    pub fn append_kept(&mut self, keep: &[bool]) -> Vec<bool> {
        let mut room = self.room();
        let taken: Vec<bool> = keep
            .iter()
            .map(|&k| {
                let take = k && room > 0;
                room -= take as usize;
                take
            })
            .collect();
        let first = self.next_id;
        self.ids
            .extend((0..keep.len() as u32).filter(|&k| taken[k as usize]).map(|k| first + k));
        let requested = keep.len() as u64;
        self.next_id += keep.len() as u32;
        self.counts.added += requested;
        self.counts.dropped += requested - taken.iter().filter(|&&t| t).count() as u64;
        taken
    }

    /// Counts `refused` particles as asked for and dropped, without giving them ids (those a
    /// call asked for too close to each other).
    pub fn refuse(&mut self, refused: usize) {
        self.counts.added += refused as u64;
        self.counts.dropped += refused as u64;
    }

    /// Removes the particles whose slot `dead` marks, keeping the others in order; `state`
    /// (per-slot arrays of the particles) is packed the same way. Returns how many left.
    pub fn remove(&mut self, dead: &[bool], state: &mut [&mut dyn Packable]) -> usize {
        assert_eq!(dead.len(), self.ids.len(), "one mark per live particle");
        let before = self.ids.len();
        pack(&mut self.ids, dead);
        for array in state.iter_mut() {
            array.pack(dead);
        }
        let removed = before - self.ids.len();
        self.counts.removed += removed as u64;
        removed
    }
}

/// A per-slot array that [`Population::remove`] packs.
pub trait Packable {
    /// Drops the entries `dead` marks, keeping the others in order.
    fn pack(&mut self, dead: &[bool]);
}

impl<T: Copy> Packable for Vec<T> {
    fn pack(&mut self, dead: &[bool]) {
        pack(self, dead);
    }
}

/// Drops `items[i]` where `dead[i]`, keeping the order (what the GPU's sort does to the dead).
fn pack<T: Copy>(items: &mut Vec<T>, dead: &[bool]) {
    let mut kept = 0;
    for i in 0..items.len() {
        if !dead[i] {
            items[kept] = items[i];
            kept += 1;
        }
    }
    items.truncate(kept);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn appends_fill_the_budget_and_drop_the_rest() {
        let mut population = Population::new(3, 5);
        assert_eq!(population.append(4), 2, "two slots were free");
        assert_eq!(population.ids(), &[0, 1, 2, 3, 4]);
        assert_eq!(population.room(), 0);
        let counts = population.counts();
        assert_eq!((counts.added, counts.dropped), (4, 2));
        assert_eq!(counts.live(), population.len() as u64);
        // Ids 5 and 6 went to the dropped particles: the next one is 7.
        let mut positions = vec![10.0, 11.0, 12.0, 13.0, 14.0];
        population.remove(&[false, true, false, false, true], &mut [&mut positions]);
        assert_eq!(population.append(1), 1);
        assert_eq!(population.ids(), &[0, 2, 3, 7]);
    }

    #[test]
    fn removal_packs_every_array_in_order_and_counts() {
        let mut population = Population::new(6, 8);
        let mut positions: Vec<f64> = (0..6).map(f64::from).collect();
        let mut velocities: Vec<[f64; 2]> = (0..6).map(|i| [i as f64, -(i as f64)]).collect();
        let dead = [true, false, false, true, false, true];
        let removed = population.remove(&dead, &mut [&mut positions, &mut velocities]);
        assert_eq!(removed, 3);
        assert_eq!(population.ids(), &[1, 2, 4]);
        assert_eq!(positions, vec![1.0, 2.0, 4.0]);
        assert_eq!(velocities, vec![[1.0, -1.0], [2.0, -2.0], [4.0, -4.0]]);
        let counts = population.counts();
        assert_eq!((counts.spawned, counts.removed, counts.live()), (6, 3, 3));
        assert_eq!(population.room(), 5);
    }

    #[test]
    fn a_restored_population_goes_on_and_bad_parts_are_refused() {
        let mut population = Population::new(5, 8);
        let mut scratch = vec![0u8; 5];
        population.remove(&[false, true, false, false, false], &mut [&mut scratch]);
        population.append(2);
        let mut restored = Population::restore(
            population.ids().to_vec(),
            population.next_id(),
            population.capacity(),
            population.counts(),
        )
        .unwrap();
        assert_eq!(restored, population);
        assert_eq!(restored.append(1), 1);
        assert_eq!(restored.ids().last(), Some(&7), "ids go on from next_id");
        let counts = population.counts();
        let refused = |ids: Vec<u32>, next: u32, capacity: usize, counts: PopulationCounts| {
            Population::restore(ids, next, capacity, counts).unwrap_err()
        };
        let ids = population.ids().to_vec();
        assert!(refused(ids.clone(), 7, 5, counts).contains("do not fit the budget of 5"));
        assert!(refused(vec![0, 2, 2, 3, 4, 5], 7, 8, counts).contains("ids[2] = 2 does not follow"));
        assert!(refused(ids.clone(), 6, 8, counts).contains("not below next_id = 6"));
        let more_removed = PopulationCounts { removed: 2, ..counts };
        assert!(refused(ids.clone(), 7, 8, more_removed).contains("give 5 live particles"));
        let contradiction = PopulationCounts { dropped: 3, ..counts };
        assert!(refused(ids, 7, 8, contradiction).contains("contradict"));
    }

    #[test]
    fn ids_stay_ascending_through_removals_and_appends() {
        let mut population = Population::new(4, 16);
        for round in 0..5 {
            let dead: Vec<bool> = (0..population.len()).map(|i| (i + round) % 3 == 0).collect();
            let mut scratch = vec![0u8; population.len()];
            population.remove(&dead, &mut [&mut scratch]);
            population.append(3);
            assert!(population.ids().windows(2).all(|w| w[0] < w[1]), "round {round}");
            assert_eq!(population.counts().live(), population.len() as u64);
        }
    }
}
