//! The GPU's side of saving and restoring: the particles read back in id order with the
//! population and the rejected count as of now (the block read with them, not the late
//! asynchronous copies), and a restore that writes them into the budget's slots. What else the
//! buffers hold is rewritten by the next step before it is read (the sort orders each cell by
//! id whatever the slots' order), so these are the whole state.

use std::cell::{Cell, RefCell};
use std::rc::Rc;

use sph_core::{ParticleState, Population};

use super::layout::{FrameStatsBlock, PopulationBlock};
use super::population::{read_pods, Pending, PopulationState};
use super::readback::{stats_callback, StatsState};
use super::GpuFluid;
use crate::sim::{Dimension, FrameStats};

impl<S: Dimension> GpuFluid<S> {
    /// The live particles now, in id order (a readback that stalls: on request only).
    pub(super) fn read_state(&self) -> ParticleState<S> {
        let capacity = self.capacity();
        let block: PopulationBlock = read_pods(&self.buffers.population, 1)[0];
        let stored = (block.count as usize).min(capacity);
        let ids: Vec<u32> = read_pods(&self.buffers.ids, stored);
        let positions: Vec<S::Stored> = read_pods(&self.buffers.positions, stored);
        let velocities: Vec<S::Stored> = read_pods(&self.buffers.velocities, stored);
        // Removed particles not yet packed out (marked NaN) are gone; the next sort counts them.
        let mut slots: Vec<usize> = (0..stored).filter(|&s| !S::load(positions[s])[0].is_nan()).collect();
        slots.sort_unstable_by_key(|&s| ids[s]);
        let mut population = self.population.get();
        population.record(block, capacity as u32);
        let mut counts = self.population_counts_with(population.counts);
        counts.removed += (stored - slots.len()) as u64;
        let mut stats = self.stats.get();
        stats.record(read_pods::<FrameStatsBlock>(&self.buffers.stats, 1)[0]);
        ParticleState {
            positions: slots.iter().map(|&s| S::load(positions[s])).collect(),
            velocities: slots.iter().map(|&s| S::load(velocities[s])).collect(),
            ids: slots.iter().map(|&s| ids[s]).collect(),
            next_id: self.next_id,
            counts,
            rejected: stats.rejected,
        }
    }

    /// Writes `state` into the first slots, with `frame` as the latest statistics. The
    /// readbacks still in flight belong to the state before: they arrive into cells of their
    /// own, which nothing reads any more.
    pub(super) fn restore_state(&mut self, state: &ParticleState<S>, frame: FrameStats) -> Result<(), String> {
        state.check()?;
        let capacity = self.capacity();
        Population::restore(state.ids.clone(), state.next_id, capacity, state.counts)?;
        let slots = |values: &[S::Vector]| {
            let mut stored: Vec<S::Stored> = values.iter().map(|&v| S::store(v)).collect();
            stored.resize(capacity, S::Stored::default());
            stored
        };
        self.buffers
            .positions
            .write(bytemuck::cast_slice(&slots(&state.positions)));
        self.buffers
            .velocities
            .write(bytemuck::cast_slice(&slots(&state.velocities)));
        let mut ids = state.ids.clone();
        ids.resize(capacity, 0);
        self.buffers.ids.write(bytemuck::cast_slice(&ids));
        // The densities of the state before would read as the restored particles'.
        self.buffers
            .densities
            .write(&vec![0u8; capacity * std::mem::size_of::<[f32; 2]>()]);
        let (population, block) = PopulationState::restored(state.counts, state.ids.len());
        self.buffers.population.write(bytemuck::bytes_of(&block));
        let (stats, rejected_word) = StatsState::restored(frame, state.rejected);
        self.buffers.stats.write_at(0, &rejected_word.to_le_bytes());
        self.population = Rc::new(Cell::new(population));
        self.stats = Rc::new(Cell::new(stats));
        self.stats_callback = stats_callback(&self.stats);
        self.pushes = Rc::new(RefCell::new(Vec::new()));
        self.refused = Default::default();
        self.pending = Pending::default();
        self.next_id = state.next_id;
        Ok(())
    }
}
