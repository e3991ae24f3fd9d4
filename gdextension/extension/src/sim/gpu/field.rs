//! The gameplay field on the GPU (`sph_core::field`): a pass after the frame's steps bins the
//! particles into the field's cells with integer atomics, and an asynchronous readback brings
//! the sums back a few frames later (never a stall), where the core turns them into the field.
//! Built only while a grid is set.

use godot::classes::RenderingDevice;
use godot::prelude::*;
use sph_core::field::{FIELD_CELL_WORDS, FIELD_VELOCITY_QUANTUM_FRACTION, MAX_FIELD_CELLS};
use sph_core::{FieldGrid, FieldSums, FluidField};

use std::cell::RefCell;
use std::rc::Rc;

use super::buffers::Buffers;
use super::layout::{groups_for, Binding, FieldPush};
use super::passes::{compile_pass, dimension_define};
use super::GpuError;
use crate::gpu::device::{ComputeList, ComputePipeline, StorageBuffer, UniformSet};
use crate::sim::Dimension;

/// Bytes of one cell's sums.
const CELL_BYTES: usize = FIELD_CELL_WORDS * 4;

/// The field pass, its sums and the latest field read back. The set drops before its pipeline
/// and the sums' buffer.
pub(super) struct FieldPass<S: Dimension> {
    set: UniformSet,
    pipeline: ComputePipeline,
    sums: StorageBuffer,
    rd: Gd<RenderingDevice>,
    /// The cells while the field is wanted.
    grid: Option<FieldGrid<S>>,
    latest: Rc<RefCell<Option<Rc<FluidField<S>>>>>,
}

impl<S: Dimension> FieldPass<S> {
    /// Compiles the pass over the simulation's `buffers` on `rd`.
    pub(super) fn new(rd: &Gd<RenderingDevice>, buffers: &Buffers) -> Result<Self, GpuError> {
        let pipeline = compile_pass(rd, "96_field", dimension_define(S::DIM)).map_err(GpuError::Shader)?;
        let sums = StorageBuffer::zeroed(rd, MAX_FIELD_CELLS * CELL_BYTES).map_err(GpuError::Device)?;
        let mut bindings = buffers.bindings(false);
        bindings.push((Binding::Field as u32, sums.rid()));
        let set = pipeline.uniform_set(&bindings).map_err(GpuError::Device)?;
        Ok(FieldPass {
            set,
            pipeline,
            sums,
            rd: rd.clone(),
            grid: None,
            latest: Rc::new(RefCell::new(None)),
        })
    }

    /// Builds the field over `grid` from the next frame on, or no longer (`None`).
    pub(super) fn set_grid(&mut self, grid: Option<FieldGrid<S>>) {
        if grid.is_none() {
            self.latest.borrow_mut().take();
        }
        self.grid = grid;
    }

    /// The latest field read back, while it is wanted.
    pub(super) fn latest(&self) -> Option<Rc<FluidField<S>>> {
        self.grid.as_ref()?;
        self.latest.borrow().clone()
    }

    /// Clears the sums (before the frame's compute list begins), while the field is wanted.
    pub(super) fn clear(&mut self) {
        if let Some(grid) = &self.grid {
            self.rd
                .buffer_clear(self.sums.rid(), 0, (grid.len() * CELL_BYTES) as u32);
        }
    }

    /// Records the binning of `particles` particles whose speed is capped at `max_speed`.
    pub(super) fn record(&self, list: &mut ComputeList, particles: u32, max_speed: f32) {
        let Some(grid) = &self.grid else {
            return;
        };
        let push = push_constant(grid, quantum(max_speed));
        list.dispatch(
            &self.pipeline,
            &self.set,
            groups_for(particles),
            Some(bytemuck::bytes_of(&push)),
        );
    }

    /// Asks for the sums the last recorded frame made; they become the latest field when they
    /// arrive, a few frames later.
    pub(super) fn read_async(&mut self, max_speed: f32) {
        let Some(grid) = self.grid else {
            return;
        };
        let quantum = quantum(max_speed) as f64;
        let latest = Rc::clone(&self.latest);
        let callback = Callable::from_fn("sph_fluid_field", move |args: &[&Variant]| {
            let Some(bytes) = args.first().and_then(|v| v.try_to::<PackedByteArray>().ok()) else {
                return;
            };
            let used = (grid.len() * CELL_BYTES).min(bytes.len()) / 4 * 4;
            let words = bytemuck::pod_collect_to_vec::<u8, i32>(&bytes.as_slice()[..used]);
            let sums = FieldSums::from_fixed(&grid, &words, quantum);
            *latest.borrow_mut() = Some(Rc::new(FluidField::new(grid, &sums)));
        });
        self.rd
            .buffer_get_data_async_ex(self.sums.rid(), &callback)
            .size_bytes((grid.len() * CELL_BYTES) as u32)
            .done();
    }
}

/// The velocity sums' unit at `max_speed`, as the shader and the decoder use it.
fn quantum(max_speed: f32) -> f32 {
    (FIELD_VELOCITY_QUANTUM_FRACTION as f32 * max_speed).max(f32::MIN_POSITIVE)
}

/// The push constant of `grid`.
fn push_constant<S: Dimension>(grid: &FieldGrid<S>, velocity_quantum: f32) -> FieldPush {
    let mut push = FieldPush {
        velocity_quantum,
        dims: [1; 4],
        ..FieldPush::default()
    };
    for axis in 0..S::DIM {
        push.origin[axis] = grid.origin[axis] as f32;
        push.cell_size[axis] = grid.cell_size[axis] as f32;
        push.dims[axis] = grid.dims[axis] as u32;
    }
    push
}
