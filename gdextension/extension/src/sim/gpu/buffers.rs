//! The fluid's buffers on the device, and the bindings of set 0 that every pass shares.

use godot::classes::RenderingDevice;
use godot::prelude::*;
use sph_core::{NeighbourSearch, MAX_COLLIDERS, MAX_COLLIDER_VERTICES};

use super::layout::{
    groups_for, Binding, ColliderBlock, ConvergenceBlock, FrameStatsBlock, SimParams, BODY_PUSH_CHANNELS,
    GRADIENT_SAMPLES, SCAN_BLOCK,
};
use crate::gpu::device::StorageBuffer;
use crate::sim::Dimension;

/// Particle state and scratch buffers.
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
    pub(super) identity_ids: StorageBuffer,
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
}

impl Buffers {
    /// The buffers of `positions.len()` particles of `S` (`max_neighbours` list entries each).
    pub(super) fn new<S: Dimension>(
        rd: &Gd<RenderingDevice>,
        params: &SimParams,
        positions: &[S::Stored],
        velocities: &[S::Stored],
    ) -> Result<Self, String> {
        let n = positions.len();
        // A stored vector or cell: vec2/ivec2 in 2D, vec4/ivec4 in 3D.
        let vector_bytes = std::mem::size_of_val(positions);
        let density_bytes = n * std::mem::size_of::<[f32; 2]>();
        let table = params.table_mask as usize + 1;
        let ids: Vec<u32> = (0..n as u32).collect();
        let ball_fraction: Vec<f32> = sph_core::ball_fraction_table::<S>().iter().map(|&f| f as f32).collect();
        Ok(Buffers {
            params: StorageBuffer::with_data(rd, bytemuck::bytes_of(params))?,
            positions: StorageBuffer::with_data(rd, bytemuck::cast_slice(positions))?,
            velocities: StorageBuffer::with_data(rd, bytemuck::cast_slice(velocities))?,
            predicted: StorageBuffer::with_data(rd, bytemuck::cast_slice(positions))?,
            velocities_next: StorageBuffer::zeroed(rd, vector_bytes)?,
            cell_keys: StorageBuffer::zeroed(rd, n * 8)?,
            cells: StorageBuffer::zeroed(rd, vector_bytes)?,
            cell_count: StorageBuffer::zeroed(rd, table * 4)?,
            cell_start: StorageBuffer::zeroed(rd, table * 4)?,
            // As many blocks as a scan of the whole table has (a dense grid has fewer keys).
            block_totals: StorageBuffer::zeroed(rd, table.div_ceil(SCAN_BLOCK as usize) * 4)?,
            arrival_ids: StorageBuffer::zeroed(rd, n * 4)?,
            sorted_predicted: StorageBuffer::zeroed(rd, vector_bytes)?,
            sorted_velocities: StorageBuffer::zeroed(rd, vector_bytes)?,
            sorted_ids: StorageBuffer::with_data(rd, bytemuck::cast_slice(&ids))?,
            sorted_cells: StorageBuffer::zeroed(rd, vector_bytes)?,
            identity_ids: StorageBuffer::with_data(rd, bytemuck::cast_slice(&ids))?,
            densities: StorageBuffer::zeroed(rd, density_bytes)?,
            lambdas: StorageBuffer::zeroed(rd, n * 4)?,
            corrected: StorageBuffer::zeroed(rd, vector_bytes)?,
            neighbour_lists: StorageBuffer::zeroed(rd, n * S::MAX_NEIGHBOURS * 4)?,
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
        })
    }

    /// Every binding of set 0; the neighbour-search view is the sorted copy in hash mode and the
    /// id-ordered state itself in brute-force mode. `flipped` swaps the view's positions with
    /// the buffer the position-based correction writes (the other side of its ping-pong).
    pub(super) fn bindings(&self, search: NeighbourSearch, flipped: bool) -> Vec<(u32, Rid)> {
        let (mut view_predicted, view_velocities, view_ids) = match search {
            NeighbourSearch::Hash => (&self.sorted_predicted, &self.sorted_velocities, &self.sorted_ids),
            NeighbourSearch::BruteForce => (&self.predicted, &self.velocities, &self.identity_ids),
        };
        let mut corrected = &self.corrected;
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
            (Binding::ViewVelocities, view_velocities.rid()),
            (Binding::ViewIds, view_ids.rid()),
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
            (Binding::Convergence, self.convergence.rid()),
        ])
    }
}

/// Bytes of one body slot's push sums: `BODY_PUSH_CHANNELS` 64-bit sums.
pub(super) const BODY_PUSH_BYTES: usize = BODY_PUSH_CHANNELS as usize * 8;

/// The `(binding, rid)` pairs of a set, from named bindings.
fn bindings(pairs: &[(Binding, Rid)]) -> Vec<(u32, Rid)> {
    pairs.iter().map(|&(b, rid)| (b as u32, rid)).collect()
}
