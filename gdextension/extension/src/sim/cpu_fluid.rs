//! The fallback backend: the f64 reference solver of `sph_core` on the CPU, in 2D or 3D, drawn
//! through the same MultiMesh (one upload per frame, since the state lives in main memory).
//! Particles and removal shapes given between frames wait for the next one, as on the GPU.

use std::collections::HashMap;
use std::ops::Range;
use std::time::Instant;

use godot::classes::RenderingServer;
use godot::prelude::*;
use std::rc::Rc;

use sph_core::solver::MIN_DENSITY;
use sph_core::{
    BodySum, Collider, CpuSolver, FieldGrid, FieldSums, FluidField, FluidParams, NeighbourSearch, ParticleState,
    PopulationCounts, SpawnData,
};

use super::{Backend, Dimension, FrameStats, RenderSettings};
use crate::sim::gpu::layout::{instance_custom_floats, instance_floats, GRADIENT_SAMPLES};

/// The fluid of dimension `S` on the CPU.
pub struct CpuFluid<S: Dimension> {
    solver: CpuSolver<S>,
    params: FluidParams<S>,
    render: RenderSettings,
    gradient: Vec<[f32; 4]>,
    multimesh: Option<Rid>,
    last_step_ms: Option<f64>,
    stats: FrameStats,
    /// The gameplay field's cells while it is wanted, and the last frame's field.
    field_grid: Option<FieldGrid<S>>,
    field: Option<Rc<FluidField<S>>>,
    /// Shapes to remove particles in (with the tally that counts them), then particles to
    /// append, before the next frame.
    removals: Vec<(Collider<S>, Option<u64>)>,
    /// Ids to remove (with the tally that counts them), after the shapes.
    id_removals: Vec<(Vec<Range<u32>>, u64)>,
    /// Particles removed through each tally's shapes.
    drained: HashMap<u64, u64>,
    appended: Appended<S>,
}

/// Particles asked for since the last frame, each with the least distance to the water it
/// needs (0: none).
struct Appended<S: Dimension> {
    positions: Vec<S::Vector>,
    velocities: Vec<S::Vector>,
    distances: Vec<f64>,
}

// Manual so that `S` itself need not be `Default`.
impl<S: Dimension> Default for Appended<S> {
    fn default() -> Self {
        Appended {
            positions: Vec::new(),
            velocities: Vec::new(),
            distances: Vec::new(),
        }
    }
}

impl<S: Dimension> CpuFluid<S> {
    /// A CPU simulation of `spawn` in a budget of `capacity` particles.
    pub fn new(spawn: SpawnData<S>, capacity: usize, params: FluidParams<S>, render: RenderSettings) -> Self {
        CpuFluid {
            solver: CpuSolver::with_capacity(spawn, capacity),
            params,
            render,
            gradient: vec![[1.0; 4]; GRADIENT_SAMPLES as usize],
            multimesh: None,
            last_step_ms: None,
            stats: FrameStats::default(),
            field_grid: None,
            field: None,
            removals: Vec::new(),
            id_removals: Vec::new(),
            drained: HashMap::new(),
            appended: Appended::default(),
        }
    }

    /// The speed colour, as the GPU's instance pass computes it.
    fn colour(&self, speed: f64) -> [f32; 4] {
        let t = (speed as f32 / self.render.speed_range.max(1e-6)).clamp(0.0, 1.0);
        let at = t * (GRADIENT_SAMPLES - 1) as f32;
        let lo = at.floor() as usize;
        let hi = (lo + 1).min(GRADIENT_SAMPLES as usize - 1);
        let f = at - lo as f32;
        let (a, b) = (self.gradient[lo], self.gradient[hi]);
        [0, 1, 2, 3].map(|k| a[k] + (b[k] - a[k]) * f)
    }

    /// The instances in the layout the GPU's instance pass writes: per particle a DIM x 4
    /// row-major transform (a uniform scale and the position), then RGBA, then (3D) the speed,
    /// the last step's density over the rest density (0 for a particle added since) and two
    /// zeros; the budget's free slots at scale 0.
    fn write_instances(&self, multimesh: Rid) {
        let size = self.render.particle_size;
        let floats = instance_floats(S::DIM) as usize;
        let mut data = Vec::with_capacity(self.solver.population().capacity() * floats);
        let rest = self.params.target_density.max(MIN_DENSITY);
        let densities = self.solver.densities();
        for (k, (x, v)) in self.solver.positions().iter().zip(self.solver.velocities()).enumerate() {
            let density = densities.get(k).copied().unwrap_or(0.0);
            for row in 0..S::DIM {
                for column in 0..3 {
                    data.push(if row == column { size } else { 0.0 });
                }
                data.push(x[row] as f32);
            }
            let speed = S::dot(*v, *v).sqrt();
            data.extend_from_slice(&self.colour(speed));
            for c in 0..instance_custom_floats(S::DIM) {
                data.push(match c {
                    0 => speed as f32,
                    1 => (density / rest) as f32,
                    _ => 0.0,
                });
            }
        }
        data.resize(self.solver.population().capacity() * floats, 0.0);
        RenderingServer::singleton().multimesh_set_buffer(multimesh, &PackedFloat32Array::from(data.as_slice()));
    }
}

impl<S: Dimension> Backend<S> for CpuFluid<S> {
    fn kind(&self) -> &'static str {
        "cpu"
    }
    fn particle_count(&self) -> usize {
        self.solver.len()
    }
    fn capacity(&self) -> usize {
        self.solver.population().capacity()
    }
    fn population(&self) -> PopulationCounts {
        self.solver.population().counts()
    }
    fn room(&self) -> usize {
        self.solver
            .population()
            .room()
            .saturating_sub(self.appended.positions.len())
    }
    fn add_particles(
        &mut self,
        positions: &[S::Vector],
        velocities: &[S::Vector],
        apart: f64,
        refused: usize,
    ) -> Range<u32> {
        let first = self.solver.population().next_id() + self.appended.positions.len() as u32;
        let pending = &mut self.appended;
        pending.positions.extend_from_slice(positions);
        pending.velocities.extend_from_slice(velocities);
        pending.distances.extend(std::iter::repeat_n(apart, positions.len()));
        self.solver.refuse_particles(refused);
        first..first + positions.len() as u32
    }
    fn remove_ids(&mut self, ranges: &[Range<u32>], tally: u64) {
        self.id_removals.push((ranges.to_vec(), tally));
    }
    fn remove_inside(&mut self, shapes: &[Collider<S>], tally: Option<u64>) -> Result<(), String> {
        self.removals.extend(shapes.iter().map(|c| (c.clone(), tally)));
        Ok(())
    }
    fn drained(&self, tally: u64) -> u64 {
        self.drained.get(&tally).copied().unwrap_or(0)
    }
    fn ids(&self) -> Vec<u32> {
        self.solver.population().ids().to_vec()
    }
    fn state(&self) -> ParticleState<S> {
        self.solver.state()
    }
    fn restore(&mut self, state: &ParticleState<S>, stats: FrameStats) -> Result<(), String> {
        self.solver.restore(state)?;
        self.stats = stats;
        self.removals.clear();
        self.id_removals.clear();
        self.appended = Appended::default();
        Ok(())
    }
    fn set_params(&mut self, params: &FluidParams<S>, render: RenderSettings) {
        self.params = *params;
        self.render = render;
    }
    fn set_gradient(&mut self, colours: &[[f32; 4]]) {
        self.gradient = colours.to_vec();
    }
    fn set_colliders(&mut self, colliders: &[Collider<S>]) {
        if self.solver.colliders() != colliders {
            self.solver.set_colliders(colliders.to_vec());
        }
    }
    fn take_body_pushes(&mut self) -> Vec<BodySum<S>> {
        self.solver.take_body_pushes()
    }
    fn attach_multimesh(&mut self, multimesh: Rid) -> Result<(), String> {
        self.multimesh = Some(multimesh);
        Ok(())
    }
    fn run_frame(&mut self, substeps: u32, search: NeighbourSearch) -> Result<(), String> {
        let (shapes, tallies): (Vec<_>, Vec<_>) = std::mem::take(&mut self.removals).into_iter().unzip();
        for (count, tally) in self.solver.remove_inside(&shapes).into_iter().zip(tallies) {
            if let Some(t) = tally {
                *self.drained.entry(t).or_default() += count as u64;
            }
        }
        for (ranges, tally) in std::mem::take(&mut self.id_removals) {
            *self.drained.entry(tally).or_default() += self.solver.remove_ids(&ranges) as u64;
        }
        let new = std::mem::take(&mut self.appended);
        self.solver
            .add_particles_clear_of_water(&new.positions, &new.velocities, &new.distances);
        if substeps > 0 {
            let start = Instant::now();
            self.solver.set_neighbour_search(search);
            // Maxima over every substep of the frame, as the GPU's atomics take them.
            let mut stats = FrameStats::default();
            for _ in 0..substeps {
                self.solver.step(&self.params, self.params.time_step);
                stats.max_acceleration = stats.max_acceleration.max(self.solver.max_acceleration());
                stats.max_speed = stats.max_speed.max(self.solver.max_speed());
                stats.list_overflows += self.solver.list_overflows();
                stats.max_iterations = stats.max_iterations.max(self.solver.last_iterations());
            }
            self.last_step_ms = Some(start.elapsed().as_secs_f64() * 1000.0 / substeps as f64);
            self.stats = stats;
        }
        if let Some(multimesh) = self.multimesh {
            self.write_instances(multimesh);
        }
        if let Some(grid) = &self.field_grid {
            let sums = FieldSums::from_particles(grid, self.solver.positions(), self.solver.velocities());
            self.field = Some(Rc::new(FluidField::new(*grid, &sums)));
        }
        Ok(())
    }
    fn positions(&self) -> Vec<S::Vector> {
        self.solver.positions().to_vec()
    }
    fn velocities(&self) -> Vec<S::Vector> {
        self.solver.velocities().to_vec()
    }
    fn densities(&self) -> Vec<[f32; 2]> {
        self.solver
            .densities()
            .iter()
            .zip(self.solver.near_densities())
            .map(|(&d, &n)| [d as f32, n as f32])
            .collect()
    }
    fn last_step_ms(&self) -> Option<f64> {
        self.last_step_ms
    }
    fn frame_stats(&self) -> FrameStats {
        self.stats
    }
    fn rejected_count(&self) -> u64 {
        self.solver.rejected_count()
    }
    fn set_field(&mut self, grid: Option<FieldGrid<S>>) {
        if grid.is_none() {
            self.field = None;
        }
        self.field_grid = grid;
    }
    fn field(&self) -> Option<Rc<FluidField<S>>> {
        self.field.clone()
    }
}
