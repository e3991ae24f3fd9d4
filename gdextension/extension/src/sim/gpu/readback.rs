//! What comes back from the device: the frame statistics, the bodies' pushes and the timestamps
//! asynchronously (a few frames late, never a stall); the population and the particles' state
//! come back in `population`.

use godot::prelude::*;
use sph_core::BodySum;

use std::cell::Cell;
use std::rc::Rc;

use super::buffers::BODY_PUSH_BYTES;
use super::colliders::decode_pushes;
use super::layout::{FrameStatsBlock, PUSH_QUANTUM_FRACTION};
use super::GpuFluid;
use crate::gpu::timestamps;
use crate::sim::{Dimension, FrameStats};

/// What the asynchronous statistics readbacks have brought so far.
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct StatsState {
    /// The latest frame's statistics.
    pub(super) frame: FrameStats,
    /// The GPU's rejected count (mod 2^32) at the latest readback.
    rejected_word: u32,
    /// The rejected count widened to 64 bits: the sum of the word's wrapping differences
    /// between readbacks (a frame rejects fewer than 2^32 particle-substeps).
    pub(super) rejected: u64,
}

impl StatsState {
    /// The state of a restored simulation: `frame` as the latest statistics, `rejected` so far,
    /// and the device's word of it.
    pub(super) fn restored(frame: FrameStats, rejected: u64) -> (Self, u32) {
        let word = rejected as u32;
        let state = StatsState {
            frame,
            rejected_word: word,
            rejected,
        };
        (state, word)
    }

    /// Takes a readback of the statistics block.
    pub(super) fn record(&mut self, block: FrameStatsBlock) {
        self.rejected += block.rejected.wrapping_sub(self.rejected_word) as u64;
        self.rejected_word = block.rejected;
        self.frame = FrameStats {
            max_speed: f32::from_bits(block.max_speed_bits) as f64,
            max_acceleration: f32::from_bits(block.max_acceleration_bits) as f64,
            list_overflows: block.list_overflows,
            max_iterations: block.max_iterations,
        };
    }
}

impl<S: Dimension> GpuFluid<S> {
    /// Sums the frame's body pushes from zero and asks for them back (they arrive a few frames
    /// later, without a stall), in the units of the frame's parameters.
    pub(super) fn read_body_pushes_async(&mut self) {
        // The shader's units, from the same f32 parameters.
        let quantum = PUSH_QUANTUM_FRACTION as f32 * self.params.particle_mass * self.params.max_speed;
        let (h, mass) = (self.params.smoothing_radius, self.params.particle_mass);
        let pushes = Rc::clone(&self.pushes);
        let callback = Callable::from_fn("sph_fluid_body_pushes", move |args: &[&Variant]| {
            let Some(bytes) = args.first().and_then(|v| v.try_to::<PackedByteArray>().ok()) else {
                return;
            };
            let frame = decode_pushes::<S>(bytes.as_slice(), quantum as f64, h as f64, mass as f64);
            let mut sums = pushes.borrow_mut();
            if sums.len() < frame.len() {
                sums.resize(frame.len(), BodySum::default());
            }
            for (sum, add) in sums.iter_mut().zip(&frame) {
                sum.add(add);
            }
        });
        let size = (self.body_slots * BODY_PUSH_BYTES) as u32;
        self.rd
            .buffer_get_data_async_ex(self.buffers.body_pushes.rid(), &callback)
            .size_bytes(size)
            .done();
    }

    /// What the readbacks brought since the last call.
    pub(super) fn take_body_pushes(&mut self) -> Vec<BodySum<S>> {
        std::mem::take(&mut *self.pushes.borrow_mut())
    }

    /// Reads the timed frame's timestamps back: the time per substep and, when profiled, each
    /// pass's.
    pub(super) fn read_timestamps(&mut self) {
        let stamps = timestamps::captured(&self.rd, &self.timestamp_prefix);
        let mut begin = None;
        for (what, time) in &stamps {
            if what == "begin" {
                begin = Some(*time);
            } else if let (Some(begin), Some(Ok(substeps))) = (begin, what.strip_prefix("end ").map(str::parse::<u32>))
            {
                self.last_step_ms = Some(timestamps::ms(time.saturating_sub(begin)) / substeps.max(1) as f64);
            }
        }
        self.pass_times = timestamps::pass_times(&stamps);
    }
}

/// The callback of the asynchronous stats readback: keeps the latest statistics in `cell` and
/// widens the rejected count.
pub(super) fn stats_callback(cell: &Rc<Cell<StatsState>>) -> Callable {
    let cell = Rc::clone(cell);
    Callable::from_fn("sph_fluid_frame_stats", move |args: &[&Variant]| {
        let Some(bytes) = args.first().and_then(|v| v.try_to::<PackedByteArray>().ok()) else {
            return;
        };
        let size = std::mem::size_of::<FrameStatsBlock>();
        if bytes.len() < size {
            return;
        }
        let mut state = cell.get();
        state.record(bytemuck::pod_read_unaligned(&bytes.as_slice()[..size]));
        cell.set(state);
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The GPU's 32-bit rejected count wraps; the readbacks' differences widen it to 64 bits.
    #[test]
    fn rejected_count_widens_across_the_wrap() {
        let mut state = StatsState::default();
        let block = |rejected: u32| FrameStatsBlock {
            rejected,
            max_speed_bits: 2.5f32.to_bits(),
            ..FrameStatsBlock::default()
        };
        state.record(block(7));
        assert_eq!(state.rejected, 7);
        state.record(block(u32::MAX - 1));
        state.record(block(3));
        assert_eq!(state.rejected, u32::MAX as u64 + 4);
        assert_eq!(state.frame.max_speed, 2.5);
    }
}
