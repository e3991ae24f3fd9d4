//! The live particles on the GPU (the contract of `sph_core::population`): the particles and
//! removal shapes given since the last frame, recorded before its steps (remove, then append);
//! the population block, read back asynchronously like the statistics (never a stall); and the
//! state read on request, in id order, as the CPU keeps it.

use godot::prelude::*;
use sph_core::{Collider, PopulationCounts, Shape};

use std::ops::Range;
use std::rc::Rc;

use super::colliders::pack_colliders;
use super::layout::{
    groups_for, BatchBlock, ColliderBlock, PopulationBlock, MAX_REMOVAL_SHAPES, REMOVAL_COUNTS_BYTES,
    REMOVAL_RANGES_BYTES,
};
use super::GpuFluid;
use crate::gpu::device::{ComputeList, StorageBuffer};
use crate::sim::Dimension;

/// What was asked for since the last frame.
pub(super) struct Pending<S: Dimension> {
    /// Position, velocity, position, velocity... of the particles to append.
    appended: Vec<S::Stored>,
    /// Their runs, in order, each appended by a dispatch of its own.
    runs: Vec<AppendRun>,
    /// The shapes to remove particles in, each with the tally that counts what it takes.
    removals: Vec<(ColliderBlock, Option<u64>)>,
    /// The id ranges to remove, likewise.
    id_ranges: Vec<(Range<u32>, u64)>,
}

impl<S: Dimension> Default for Pending<S> {
    fn default() -> Self {
        Pending {
            appended: Vec::new(),
            runs: Vec::new(),
            removals: Vec::new(),
            id_ranges: Vec::new(),
        }
    }
}

/// A frame's removal batch: its shapes, then its id ranges.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Removals {
    shapes: u32,
    ranges: u32,
}

impl Removals {
    /// Whether the batch removes anything.
    pub(super) fn any(&self) -> bool {
        self.shapes + self.ranges > 0
    }
}

/// Consecutive particles of the appended buffer that need the same distance to the water.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct AppendRun {
    count: u32,
    /// A particle closer than this to a live one is dropped (0: none is).
    apart: f32,
}

/// What the asynchronous readbacks of the population block have brought, and what was decided
/// here: particles beyond the budget in one frame's batch never reach the GPU.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct PopulationState {
    /// The block at the latest readback.
    words: PopulationBlock,
    /// Its counts widened to 64 bits (sums of the words' wrapping differences).
    pub(super) counts: PopulationCounts,
    /// Live particles at the latest readback.
    pub(super) live: u64,
}

impl PopulationState {
    /// The state of `spawned` particles before any readback.
    pub(super) fn new(spawned: usize) -> Self {
        PopulationState {
            words: PopulationBlock {
                count: spawned as u32,
                ..PopulationBlock::default()
            },
            counts: PopulationCounts {
                spawned: spawned as u64,
                ..PopulationCounts::default()
            },
            live: spawned as u64,
        }
    }

    /// The state of a restored population of `live` particles with `counts`, and the block
    /// that goes with it on the device.
    pub(super) fn restored(counts: PopulationCounts, live: usize) -> (Self, PopulationBlock) {
        // The device's words are the counts mod 2^32; the readbacks widen their differences.
        let words = PopulationBlock {
            count: live as u32,
            added: counts.added as u32,
            dropped: counts.dropped as u32,
            removed: counts.removed as u32,
        };
        let state = PopulationState {
            words,
            counts,
            live: live as u64,
        };
        (state, words)
    }

    /// Takes a readback of the block (of a budget of `capacity`).
    pub(super) fn record(&mut self, block: PopulationBlock, capacity: u32) {
        let widen = |now: u32, before: u32| now.wrapping_sub(before) as u64;
        self.counts.added += widen(block.added, self.words.added);
        self.counts.dropped += widen(block.dropped, self.words.dropped);
        self.counts.removed += widen(block.removed, self.words.removed);
        // An append that found no room still moved the counter.
        self.live = block.count.min(capacity) as u64;
        self.words = block;
    }
}

/// A removal shape the remove pass can test: one without entries in the collider table.
fn without_table<S: Dimension>(shape: &Shape<S>) -> bool {
    shape.table_entries().is_empty()
}

impl<S: Dimension> GpuFluid<S> {
    /// Appends particles before the next frame's steps, as many as its batch holds (the
    /// budget); the rest, and `refused` more, are dropped and counted here. The append pass
    /// drops those closer than `apart` to the water. Returns the ids the batch gives them.
    pub(super) fn queue_particles(
        &mut self,
        positions: &[S::Vector],
        velocities: &[S::Vector],
        apart: f64,
        refused: usize,
    ) -> Range<u32> {
        let queued = self.pending.appended.len() / 2;
        let taken = positions.len().min(self.capacity() - queued);
        for (&x, &v) in positions[..taken].iter().zip(velocities) {
            self.pending.appended.extend([S::store(x), S::store(v)]);
        }
        let run = AppendRun {
            count: taken as u32,
            apart: apart as f32,
        };
        match self.pending.runs.last_mut() {
            Some(last) if last.apart == run.apart => last.count += run.count,
            _ if run.count > 0 => self.pending.runs.push(run),
            _ => {}
        }
        let refused = (refused + positions.len() - taken) as u64;
        self.refused.added += refused;
        self.refused.dropped += refused;
        let first = self.next_id.wrapping_add(queued as u32);
        first..first.wrapping_add(taken as u32)
    }

    /// Removes the particles whose ids are in `ranges` before the next frame's steps, after the
    /// shapes, counted in `tally`.
    pub(super) fn queue_id_removals(&mut self, ranges: &[Range<u32>], tally: u64) {
        self.pending.id_ranges.extend(ranges.iter().map(|r| (r.clone(), tally)));
    }

    /// Removes the particles inside `shapes` before the next frame's steps, counted in `tally`.
    pub(super) fn queue_removals(&mut self, shapes: &[Collider<S>], tally: Option<u64>) -> Result<(), String> {
        if let Some(c) = shapes.iter().find(|c| !without_table(&c.shape)) {
            return Err(format!(
                "a {} cannot remove particles on the GPU: use a circle, rectangle, capsule, sphere, box or cylinder",
                Shape::<S>::KIND_NAMES[c.shape.kind() as usize].to_lowercase()
            ));
        }
        let (blocks, _) = pack_colliders(shapes, &Default::default());
        self.pending.removals.extend(blocks.into_iter().map(|b| (b, tally)));
        Ok(())
    }

    /// Uploads what is pending (before the frame's compute list begins): the removal shapes
    /// and id ranges after their counts, cleared (as many as a batch holds: the rest wait), and
    /// the particles; returns how many shapes and ranges, the particles' runs, and each
    /// entry's tally.
    pub(super) fn upload_pending(&mut self) -> (Removals, Vec<AppendRun>, Vec<Option<u64>>) {
        let max = MAX_REMOVAL_SHAPES as usize;
        let shapes = self.pending.removals.len().min(max);
        let ranges = self.pending.id_ranges.len().min(max - shapes);
        let mut tallies = Vec::new();
        if shapes + ranges > 0 {
            let (batch, t): (Vec<ColliderBlock>, Vec<_>) = self.pending.removals.drain(..shapes).unzip();
            tallies = t;
            let mut words = vec![0u32; REMOVAL_COUNTS_BYTES / 4 + REMOVAL_RANGES_BYTES / 4];
            for (k, (ids, tally)) in self.pending.id_ranges.drain(..ranges).enumerate() {
                let at = REMOVAL_COUNTS_BYTES / 4 + 2 * k;
                (words[at], words[at + 1]) = (ids.start, ids.end);
                tallies.push(Some(tally));
            }
            let mut bytes: Vec<u8> = bytemuck::cast_slice(&words).to_vec();
            bytes.extend_from_slice(bytemuck::cast_slice(&batch));
            self.buffers.removals.write(&bytes);
        }
        if !self.pending.appended.is_empty() {
            self.buffers
                .appended
                .write(bytemuck::cast_slice(&std::mem::take(&mut self.pending.appended)));
        }
        let removals = Removals {
            shapes: shapes as u32,
            ranges: ranges as u32,
        };
        (removals, std::mem::take(&mut self.pending.runs), tallies)
    }

    /// Asks for the counts of this frame's removal shapes (they arrive a few frames later,
    /// without a stall) and adds each to its shape's tally.
    pub(super) fn read_drained_async(&mut self, tallies: Vec<Option<u64>>) {
        let drained = Rc::clone(&self.drained);
        let callback = Callable::from_fn("sph_fluid_drained", move |args: &[&Variant]| {
            let Some(bytes) = args.first().and_then(|v| v.try_to::<PackedByteArray>().ok()) else {
                return;
            };
            let counts: Vec<u32> =
                bytemuck::pod_collect_to_vec(&bytes.as_slice()[..REMOVAL_COUNTS_BYTES.min(bytes.len())]);
            let mut drained = drained.borrow_mut();
            for (count, tally) in counts.into_iter().zip(&tallies) {
                if let Some(t) = tally {
                    *drained.entry(*t).or_default() += count as u64;
                }
            }
        });
        self.rd
            .buffer_get_data_async_ex(self.buffers.removals.rid(), &callback)
            .size_bytes(REMOVAL_COUNTS_BYTES as u32)
            .done();
    }

    /// Records the remove and append passes of what [`Self::upload_pending`] uploaded: removal
    /// first, so that a new particle is never taken by an older shape.
    pub(super) fn record_pending(&mut self, list: &mut ComputeList, removals: Removals, runs: &[AppendRun]) {
        if removals.any() {
            let batch = BatchBlock {
                count: removals.shapes,
                ranges: removals.ranges,
                ..BatchBlock::default()
            };
            let groups = groups_for(self.params.particle_count);
            self.common
                .remove
                .dispatch_with(list, groups, bytemuck::bytes_of(&batch));
        }
        let mut first = 0;
        for run in runs {
            let batch = BatchBlock {
                count: run.count,
                first_id: self.next_id,
                first,
                apart: run.apart,
                ..BatchBlock::default()
            };
            first += run.count;
            self.next_id = self.next_id.wrapping_add(run.count);
            self.appended_total += run.count as u64;
            self.common
                .append
                .dispatch_with(list, groups_for(run.count), bytemuck::bytes_of(&batch));
        }
    }

    /// Asks for the population block (it arrives a few frames later, without a stall).
    pub(super) fn read_population_async(&mut self) {
        let cell = Rc::clone(&self.population);
        let capacity = self.params.particle_count;
        let callback = Callable::from_fn("sph_fluid_population", move |args: &[&Variant]| {
            let Some(bytes) = args.first().and_then(|v| v.try_to::<PackedByteArray>().ok()) else {
                return;
            };
            let size = std::mem::size_of::<PopulationBlock>();
            if bytes.len() < size {
                return;
            }
            let mut state = cell.get();
            state.record(bytemuck::pod_read_unaligned(&bytes.as_slice()[..size]), capacity);
            cell.set(state);
        });
        self.rd.buffer_get_data_async(self.buffers.population.rid(), &callback);
    }

    /// The budget.
    pub(super) fn capacity(&self) -> usize {
        self.params.particle_count as usize
    }

    /// What came and went, as of the latest readback.
    pub(super) fn population_counts(&self) -> PopulationCounts {
        self.population_counts_with(self.population.get().counts)
    }

    /// The device's counts `gpu` with the particles refused here.
    pub(super) fn population_counts_with(&self, gpu: PopulationCounts) -> PopulationCounts {
        PopulationCounts {
            spawned: gpu.spawned,
            added: gpu.added + self.refused.added,
            dropped: gpu.dropped + self.refused.dropped,
            removed: gpu.removed,
        }
    }

    /// Free slots for particles queued from now on: the budget less the live particles at the
    /// latest readback, those appended since it and those pending.
    pub(super) fn room(&self) -> usize {
        let counted = self.population.get().counts.added;
        let in_flight = self.appended_total.saturating_sub(counted) as usize + self.pending.appended.len() / 2;
        self.capacity().saturating_sub(self.live() + in_flight)
    }

    /// Live particles, as of the latest readback.
    pub(super) fn live(&self) -> usize {
        self.population.get().live as usize
    }

    /// The slots of the particles now (a readback), ordered by id, with the ids: removed
    /// particles not yet packed out are left out.
    fn slots_by_id(&self) -> (Vec<usize>, Vec<u32>) {
        let block: PopulationBlock = read_pods(&self.buffers.population, 1)[0];
        let stored = (block.count as usize).min(self.capacity());
        let ids: Vec<u32> = read_pods(&self.buffers.ids, stored);
        let positions: Vec<S::Stored> = read_pods(&self.buffers.positions, stored);
        let mut slots: Vec<usize> = (0..stored).filter(|&s| !S::load(positions[s])[0].is_nan()).collect();
        slots.sort_unstable_by_key(|&s| ids[s]);
        let sorted = slots.iter().map(|&s| ids[s]).collect();
        (slots, sorted)
    }

    /// The ids of the particles now, ascending (a readback).
    pub(super) fn read_ids(&self) -> Vec<u32> {
        self.slots_by_id().1
    }

    /// Stored vectors of every particle in `buffer` (by slot), in id order (a readback).
    pub(super) fn read_vectors(&self, buffer: &StorageBuffer) -> Vec<S::Vector> {
        let (slots, _) = self.slots_by_id();
        let by_slot: Vec<S::Stored> = read_pods(buffer, self.capacity());
        slots.iter().map(|&s| S::load(by_slot[s])).collect()
    }

    /// `[density, near density]` in id order, as of the last step (a readback); 0 for a
    /// particle appended since.
    pub fn densities(&self) -> Vec<[f32; 2]> {
        let (slots, ids) = self.slots_by_id();
        // The last step wrote the densities by slot of its order, which is the slots' order now.
        let by_slot: Vec<[f32; 2]> = read_pods(&self.buffers.densities, self.capacity());
        let stepped: Vec<u32> = read_pods(&self.buffers.sorted_ids, self.capacity());
        slots
            .iter()
            .zip(ids)
            .map(|(&s, id)| if stepped[s] == id { by_slot[s] } else { [0.0; 2] })
            .collect()
    }
}

/// The first `count` values of type `T` in `buffer` (a readback: stalls, on request only).
pub(super) fn read_pods<T: bytemuck::Pod>(buffer: &StorageBuffer, count: usize) -> Vec<T> {
    let bytes = buffer.read();
    bytemuck::pod_collect_to_vec::<u8, T>(&bytes.as_slice()[..count * std::mem::size_of::<T>()])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The GPU's 32-bit counts wrap; the readbacks' differences widen them, and the live count
    /// is capped at the budget while an append overran it.
    #[test]
    fn counts_widen_across_the_wrap_and_live_stays_in_the_budget() {
        let mut state = PopulationState::new(10);
        state.record(
            PopulationBlock {
                count: 30,
                added: 25,
                dropped: 5,
                removed: u32::MAX,
            },
            20,
        );
        assert_eq!(state.live, 20);
        state.record(
            PopulationBlock {
                count: 12,
                added: 25,
                dropped: 5,
                removed: 2,
            },
            20,
        );
        let c = state.counts;
        assert_eq!((c.added, c.dropped, c.removed), (25, 5, u32::MAX as u64 + 3));
        assert_eq!(state.live, 12);
    }
}
