//! The fluid's buffers on the device, and the bindings of set 0 that every pass shares.

use godot::classes::RenderingDevice;
use godot::prelude::*;
use sph_core::{MAX_COLLIDERS, MAX_COLLIDER_VERTICES};

use super::layout::{
    groups_for, Binding, ColliderBlock, ConvergenceBlock, FrameStatsBlock, PopulationBlock, SimParams,
    BODY_PUSH_CHANNELS, GRADIENT_SAMPLES, MAX_REMOVAL_SHAPES, REMOVAL_COUNTS_BYTES, REMOVAL_RANGES_BYTES, SCAN_BLOCK,
};
use crate::gpu::device::StorageBuffer;
use crate::sim::Dimension;

/// Particle state and scratch buffers, each sized for the budget.
pub(super) struct Buffers {
    pub(super) params: StorageBuffer,
    pub(super) positions: StorageBuffer,
    pub(super) velocities: StorageBuffer,
    predicted: StorageBuffer,
    velocities_next: StorageBuffer,
    cell_keys: StorageBuffer,
    cells: StorageBuffer,
    cell_count: StorageBuffer,
    cell_start: StorageBuffer,
    block_totals: StorageBuffer,
    arrival_ids: StorageBuffer,
    sorted_predicted: StorageBuffer,
    sorted_velocities: StorageBuffer,
    pub(super) sorted_ids: StorageBuffer,
    sorted_cells: StorageBuffer,
    sorted_positions: StorageBuffer,
    pub(super) ids: StorageBuffer,
    pub(super) population: StorageBuffer,
    pub(super) appended: StorageBuffer,
    pub(super) removals: StorageBuffer,
    pub(super) densities: StorageBuffer,
    lambdas: StorageBuffer,
    corrected: StorageBuffer,
    neighbour_lists: StorageBuffer,
    neighbour_counts: StorageBuffer,
    pub(super) gradient: StorageBuffer,
    pub(super) stats: StorageBuffer,
    pub(super) colliders: StorageBuffer,
    pub(super) collider_table: StorageBuffer,
    pub(super) body_pushes: StorageBuffer,
    ball_fraction: StorageBuffer,
    convergence: StorageBuffer,
    /// Replaced, with the passes that bind it, when the grids outgrow it.
    pub(super) distance_grids: StorageBuffer,
}

impl Buffers {
    /// Bytes per particle of the largest buffer, the neighbour lists: what the storage-buffer
    /// range bounds the budget by.
    pub(super) fn largest_bytes_per_particle<S: Dimension>() -> u64 {
        (S::MAX_NEIGHBOURS * std::mem::size_of::<u32>()) as u64
    }

    /// The buffers of a budget of `params.particle_count` particles of `S` (`max_neighbours`
    /// list entries each), the first holding `positions` and `velocities` (ids from 0).
    pub(super) fn new<S: Dimension>(
        rd: &Gd<RenderingDevice>,
        params: &SimParams,
        positions: &[S::Stored],
        velocities: &[S::Stored],
    ) -> Result<Self, String> {
        let n = params.particle_count as usize;
        // A stored vector or cell: vec2/ivec2 in 2D, vec4/ivec4 in 3D.
        let vector_bytes = n * std::mem::size_of::<S::Stored>();
        let density_bytes = n * std::mem::size_of::<[f32; 2]>();
        // The table's keys and the removed particles' one after them.
        let keys = params.table_mask as usize + 2;
        let ids: Vec<u32> = (0..n as u32).collect();
        let population = PopulationBlock {
            count: positions.len() as u32,
            ..PopulationBlock::default()
        };
        let state = |data: &[S::Stored]| {
            let mut bytes = bytemuck::cast_slice::<S::Stored, u8>(data).to_vec();
            bytes.resize(vector_bytes, 0);
            StorageBuffer::with_data(rd, &bytes)
        };
        let ball_fraction: Vec<f32> = sph_core::ball_fraction_table::<S>().iter().map(|&f| f as f32).collect();
        Ok(Buffers {
            params: StorageBuffer::with_data(rd, bytemuck::bytes_of(params))?,
            positions: state(positions)?,
            velocities: state(velocities)?,
            predicted: state(positions)?,
            velocities_next: StorageBuffer::zeroed(rd, vector_bytes)?,
            cell_keys: StorageBuffer::zeroed(rd, n * 8)?,
            cells: StorageBuffer::zeroed(rd, vector_bytes)?,
            cell_count: StorageBuffer::zeroed(rd, keys * 4)?,
            cell_start: StorageBuffer::zeroed(rd, keys * 4)?,
            // As many blocks as a scan of the whole table has (a dense grid has fewer keys).
            block_totals: StorageBuffer::zeroed(rd, keys.div_ceil(SCAN_BLOCK as usize) * 4)?,
            arrival_ids: StorageBuffer::zeroed(rd, n * 4)?,
            sorted_predicted: StorageBuffer::zeroed(rd, vector_bytes)?,
            sorted_velocities: StorageBuffer::zeroed(rd, vector_bytes)?,
            sorted_ids: StorageBuffer::with_data(rd, bytemuck::cast_slice(&ids))?,
            sorted_cells: StorageBuffer::zeroed(rd, vector_bytes)?,
            sorted_positions: StorageBuffer::zeroed(rd, vector_bytes)?,
            ids: StorageBuffer::with_data(rd, bytemuck::cast_slice(&ids))?,
            population: StorageBuffer::with_data(rd, bytemuck::bytes_of(&population))?,
            // A position and a velocity per slot: a frame appends at most the budget.
            appended: StorageBuffer::zeroed(rd, 2 * vector_bytes)?,
            removals: StorageBuffer::zeroed(
                rd,
                REMOVAL_COUNTS_BYTES
                    + REMOVAL_RANGES_BYTES
                    + MAX_REMOVAL_SHAPES as usize * std::mem::size_of::<ColliderBlock>(),
            )?,
            densities: StorageBuffer::zeroed(rd, density_bytes)?,
            lambdas: StorageBuffer::zeroed(rd, n * 4)?,
            corrected: StorageBuffer::zeroed(rd, vector_bytes)?,
            neighbour_lists: StorageBuffer::zeroed(rd, n * Self::largest_bytes_per_particle::<S>() as usize)?,
            neighbour_counts: StorageBuffer::zeroed(rd, n * 4)?,
            gradient: StorageBuffer::zeroed(rd, GRADIENT_SAMPLES as usize * 16)?,
            stats: StorageBuffer::zeroed(rd, std::mem::size_of::<FrameStatsBlock>())?,
            colliders: StorageBuffer::zeroed(rd, MAX_COLLIDERS * std::mem::size_of::<ColliderBlock>())?,
            collider_table: StorageBuffer::zeroed(rd, MAX_COLLIDER_VERTICES * 16)?,
            body_pushes: StorageBuffer::zeroed(rd, MAX_COLLIDERS * BODY_PUSH_BYTES)?,
            ball_fraction: StorageBuffer::with_data(rd, bytemuck::cast_slice(&ball_fraction))?,
            // The block, then a compression sum per workgroup of the constraint pass.
            convergence: StorageBuffer::zeroed(
                rd,
                std::mem::size_of::<ConvergenceBlock>() + groups_for(n as u32) as usize * 4,
            )?,
            distance_grids: StorageBuffer::zeroed(rd, 16)?,
        })
    }

    /// Every binding of set 0. `flipped` swaps the view's positions with the buffer the
    /// position-based correction writes (the other side of its ping-pong).
    pub(super) fn bindings(&self, flipped: bool) -> Vec<(u32, Rid)> {
        let (mut view_predicted, mut corrected) = (&self.sorted_predicted, &self.corrected);
        if flipped {
            std::mem::swap(&mut view_predicted, &mut corrected);
        }
        bindings(&[
            (Binding::Params, self.params.rid()),
            (Binding::Positions, self.positions.rid()),
            (Binding::Velocities, self.velocities.rid()),
            (Binding::Predicted, self.predicted.rid()),
            (Binding::VelocitiesNext, self.velocities_next.rid()),
            (Binding::CellKeys, self.cell_keys.rid()),
            (Binding::Cells, self.cells.rid()),
            (Binding::CellCount, self.cell_count.rid()),
            (Binding::CellStart, self.cell_start.rid()),
            (Binding::BlockTotals, self.block_totals.rid()),
            (Binding::ArrivalIds, self.arrival_ids.rid()),
            (Binding::ViewPredicted, view_predicted.rid()),
            (Binding::ViewVelocities, self.sorted_velocities.rid()),
            (Binding::ViewIds, self.sorted_ids.rid()),
            (Binding::ViewCells, self.sorted_cells.rid()),
            (Binding::ViewDensities, self.densities.rid()),
            (Binding::ViewLambdas, self.lambdas.rid()),
            (Binding::ViewCorrected, corrected.rid()),
            (Binding::NeighbourLists, self.neighbour_lists.rid()),
            (Binding::NeighbourCounts, self.neighbour_counts.rid()),
            (Binding::Gradient, self.gradient.rid()),
            (Binding::Stats, self.stats.rid()),
            (Binding::Colliders, self.colliders.rid()),
            (Binding::ColliderTable, self.collider_table.rid()),
            (Binding::BodyPushes, self.body_pushes.rid()),
            (Binding::BallFraction, self.ball_fraction.rid()),
            (Binding::Ids, self.ids.rid()),
            (Binding::ViewPositions, self.sorted_positions.rid()),
            (Binding::Population, self.population.rid()),
            (Binding::Appended, self.appended.rid()),
            (Binding::Removals, self.removals.rid()),
            (Binding::Convergence, self.convergence.rid()),
        ])
    }

    /// The bindings of the solver's passes: every one, and the distance grids, which only
    /// they read (so that replacing that buffer leaves the other passes' sets valid).
    pub(super) fn solver_bindings(&self, flipped: bool) -> Vec<(u32, Rid)> {
        let mut all = self.bindings(flipped);
        all.push((Binding::DistanceGrids as u32, self.distance_grids.rid()));
        all
    }
}

/// Bytes of one body slot's push sums: `BODY_PUSH_CHANNELS` 64-bit sums.
pub(super) const BODY_PUSH_BYTES: usize = BODY_PUSH_CHANNELS as usize * 8;

/// The `(binding, rid)` pairs of a set, from named bindings.
fn bindings(pairs: &[(Binding, Rid)]) -> Vec<(u32, Rid)> {
    pairs.iter().map(|&(b, rid)| (b as u32, rid)).collect()
}
