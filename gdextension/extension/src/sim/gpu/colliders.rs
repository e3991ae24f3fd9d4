//! The scene's colliders as the passes read them, and what the fluid gave their bodies as the
//! passes sum it.

use std::sync::Arc;

use glam::DVec3;
use sph_core::collider::DistanceGrid;
use sph_core::{BodySum, Collider, Shape, MAX_COLLIDERS, MAX_COLLIDER_VERTICES};

use super::layout::{ColliderBlock, BODY_PUSH_CHANNELS};
use crate::sim::Dimension;

/// The distance grids in the grid buffer: each grid (by identity) and the index of its first
/// value; a grid's distances are followed by as many share corrections.
pub(super) struct GridTable<S: Dimension> {
    grids: Vec<(Arc<DistanceGrid<S>>, u32)>,
}

impl<S: Dimension> Default for GridTable<S> {
    fn default() -> Self {
        GridTable { grids: Vec::new() }
    }
}

impl<S: Dimension> GridTable<S> {
    /// The distinct grids of `colliders` (the first `MAX_COLLIDERS`), in order, one after
    /// another.
    pub(super) fn of(colliders: &[Collider<S>]) -> Self {
        let mut table = GridTable::default();
        let mut next = 0u32;
        for c in colliders.iter().take(MAX_COLLIDERS) {
            if let Shape::Grid { grid } = &c.shape {
                if table.first_value(grid).is_none() {
                    table.grids.push((grid.clone(), next));
                    next += 2 * grid.values.len() as u32;
                }
            }
        }
        table
    }

    /// Whether both hold the same grids at the same places.
    pub(super) fn same(&self, other: &Self) -> bool {
        self.grids.len() == other.grids.len()
            && self
                .grids
                .iter()
                .zip(&other.grids)
                .all(|(a, b)| Arc::ptr_eq(&a.0, &b.0) && a.1 == b.1)
    }

    /// Where `grid`'s values start, when it is here.
    fn first_value(&self, grid: &Arc<DistanceGrid<S>>) -> Option<u32> {
        self.grids.iter().find(|(g, _)| Arc::ptr_eq(g, grid)).map(|&(_, at)| at)
    }

    /// Every grid's distances and share corrections (0 where it has none), in order.
    pub(super) fn values(&self) -> Vec<f32> {
        let mut values = Vec::new();
        for (g, _) in &self.grids {
            values.extend_from_slice(&g.values);
            if g.shares.len() == g.values.len() {
                values.extend_from_slice(&g.shares);
            } else {
                values.resize(values.len() + g.values.len(), 0.0);
            }
        }
        values
    }

    /// How many grids there are.
    pub(super) fn len(&self) -> usize {
        self.grids.len()
    }
}

/// The colliders as the GPU reads them: the blocks and the shared table of polygon vertices and
/// hull planes; a distance grid must be in `grids`, or its collider is left out.
pub(super) fn pack_colliders<S: Dimension>(
    colliders: &[Collider<S>],
    grids: &GridTable<S>,
) -> (Vec<ColliderBlock>, Vec<[f32; 4]>) {
    let f32s = |v: [f64; 4]| v.map(|x| x as f32);
    let lanes = |v: S::Vector, w: f64| {
        let mut out = [0.0, 0.0, 0.0, w as f32];
        for (axis, lane) in out.iter_mut().enumerate().take(S::DIM) {
            *lane = v[axis] as f32;
        }
        out
    };
    let mut table = Vec::new();
    let blocks = colliders
        .iter()
        .take(MAX_COLLIDERS)
        .filter_map(|c| {
            let entries = c.shape.table_entries();
            // The node keeps to the table's size; a shape past it is left out, never read
            // past the buffer.
            if table.len() + entries.len() > MAX_COLLIDER_VERTICES {
                return None;
            }
            let (mut first_entry, mut grid_size) = (table.len() as u32, [0u32; 4]);
            if let Shape::Grid { grid } = &c.shape {
                first_entry = grids.first_value(grid)?;
                grid_size = [grid.size[0], grid.size[1], grid.size[2], 0];
            }
            let first = table.len();
            table.extend(entries.into_iter().map(f32s));
            let w = c.angular_velocity;
            Some(ColliderBlock {
                centre: lanes(c.centre, c.shape.bounding_radius()),
                rotation: f32s(c.rotation),
                extents: f32s(c.shape.extents()),
                linear_velocity: lanes(c.linear_velocity, 0.0),
                angular_velocity: [w.x as f32, w.y as f32, w.z as f32, 0.0],
                centre_of_mass: lanes(c.centre_of_mass, 0.0),
                kind: c.shape.kind(),
                first_entry,
                entry_count: (table.len() - first) as u32,
                body: c.body,
                grid_size,
            })
        })
        .collect();
    (blocks, table)
}

/// The body slots' sums of a readback, in fluid units: the fixed-point sums times their quanta
/// (`quantum` for the impulse, `quantum * h` for the angular impulse, `quantum / mass` for the
/// velocities).
pub(super) fn decode_pushes<S: Dimension>(bytes: &[u8], quantum: f64, h: f64, mass: f64) -> Vec<BodySum<S>> {
    let words: Vec<u32> = bytemuck::pod_collect_to_vec(&bytes[..bytes.len() / 4 * 4]);
    let sum = |slot: usize, channel: usize| {
        let at = (slot * BODY_PUSH_CHANNELS as usize + channel) * 2;
        ((words[at] as u64 | (words[at + 1] as u64) << 32) as i64) as f64
    };
    let vector = |slot: usize, first: usize, unit: f64| {
        let mut v = S::splat(0.0);
        for axis in 0..S::DIM {
            v[axis] = sum(slot, first + axis) * unit;
        }
        v
    };
    (0..words.len() / (BODY_PUSH_CHANNELS as usize * 2))
        .map(|slot| BodySum {
            impulse: vector(slot, 0, quantum),
            angular_impulse: DVec3::new(sum(slot, 3), sum(slot, 4), sum(slot, 5)) * (quantum * h),
            contact_velocities: vector(slot, 6, quantum / mass),
            contacts: sum(slot, 9),
        })
        .collect()
}
