//! The fluid on the GPU: the step as an ordered list of compute passes, in 2D and 3D (the file
//! names in `shaders/fluid/` follow the same order, compiled with the dimension as `DIM`):
//! predict (and the counting sort's count) -> hash (scan, scatter, reorder) -> density -> forces
//! -> integrate (which clears the counts for the next step), then write instances for drawing.
//! State stays on the GPU; reading it back happens only when asked for.
//!
//! `layout` is the ABI the passes share with Rust, `passes` compiles them per variant, `buffers`
//! holds the state they bind, `colliders` packs the scene's colliders and decodes what the fluid
//! gave them, `readback` brings statistics, pushes and timestamps back, `population` adds and
//! removes particles and brings the live count and the state back, `field` bins the gameplay
//! field when something asks the water, `state` saves and restores the particles.

mod buffers;
mod colliders;
mod field;
pub mod layout;
mod passes;
mod population;
mod readback;
mod state;

use godot::classes::rendering_device::Limit;
use godot::classes::{Engine, RenderingDevice, RenderingServer};
use godot::prelude::*;
use sph_core::{
    BodySum, Collider, FieldGrid, FluidField, FluidParams, NeighbourSearch, ParticleState, PopulationCounts, Solver,
    MAX_COLLIDERS, NO_BODY,
};

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::marker::PhantomData;
use std::ops::Range;
use std::rc::Rc;

use super::{sim_params, Backend, Dimension, FrameStats, RenderSettings};

use crate::gpu::device::{ComputeList, ComputePipeline, StorageBuffer, UniformSet};
use crate::gpu::source::ShaderError;
use buffers::{Buffers, BODY_PUSH_BYTES};
use colliders::{pack_colliders, GridTable};
use field::FieldPass;
use layout::{groups_for, Binding, ColliderBlock, FrameStatsBlock, SimParams, WORKGROUP_SIZE};
use passes::{compile_pass, dimension_define, CommonPasses, SolverPasses};
pub use passes::{Features, SHADER_FAULT_VARIABLE};
use population::{Pending, PopulationState};
use readback::{stats_callback, StatsState};

/// Why the GPU simulation could not be made.
#[derive(Debug)]
pub enum GpuError {
    /// A shader failed to compile.
    Shader(ShaderError),
    /// The device refused a resource.
    Device(String),
}

impl std::fmt::Display for GpuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GpuError::Shader(e) => write!(f, "shader error: {e}"),
            GpuError::Device(e) => write!(f, "device error: {e}"),
        }
    }
}

/// The fluid of dimension `S` on the main RenderingDevice (the one that draws). Fields drop in
/// order: uniform sets and pipelines, then buffers.
pub struct GpuFluid<S: Dimension> {
    common: CommonPasses,
    solver_passes: HashMap<Features, SolverPasses>,
    instance_set: Option<UniformSet>,
    write_instances: ComputePipeline,
    /// The gameplay field's pass, made when it is first wanted (or why it could not be).
    field: Option<Result<FieldPass<S>, String>>,
    buffers: Buffers,
    rd: Gd<RenderingDevice>,
    params: SimParams,
    solver: Solver,
    iterations: u32,
    /// Dispatches recorded by the last frame that ran substeps.
    last_dispatches: u32,
    /// Names this simulation's timestamps start with; the end one carries the substep count.
    timestamp_prefix: String,
    /// The engine frame whose first run is being timed (the device holds few timestamps).
    timed_frame: Option<u64>,
    last_step_ms: Option<f64>,
    /// Timestamps around the passes of the timed frame's first step, and what they measured.
    profile_passes: bool,
    pass_times: Vec<(String, f64)>,
    /// Filled by asynchronous readbacks a few frames late.
    stats: Rc<Cell<StatsState>>,
    stats_callback: Callable,
    /// The colliders as last uploaded, and the body slots they use.
    collider_blocks: Vec<ColliderBlock>,
    collider_table: Vec<[f32; 4]>,
    grids: GridTable<S>,
    body_slots: usize,
    /// The body pushes the readbacks brought since the last `take_body_pushes`.
    pushes: Rc<RefCell<Vec<BodySum<S>>>>,
    /// Particles and removal shapes for the next frame.
    pending: Pending<S>,
    /// The population as the readbacks brought it.
    population: Rc<Cell<PopulationState>>,
    /// Particles refused here: more in one frame than the budget.
    refused: PopulationCounts,
    /// The id the next appended particle gets.
    next_id: u32,
    /// Particles uploaded to the append pass since the start.
    appended_total: u64,
    /// Per tally, the particles its removal shapes took, as the readbacks brought them.
    drained: Rc<RefCell<HashMap<u64, u64>>>,
    dimension: PhantomData<S>,
}

/// The bytes a storage buffer may span. Godot's RenderingDevice does not report the device's
/// own range (Vulkan's maxStorageBufferRange), so this is what desktop GPUs give at least:
/// Intel's 1 GiB (NVIDIA and AMD report 4 GiB). Vulkan's guaranteed 128 MiB, which some mobile
/// GPUs report, would cap 3D at 209,715 particles where desktop GPUs run millions.
pub const STORAGE_BUFFER_RANGE: u64 = 1 << 30;

/// The most particles for a device of `workgroups` workgroups per dispatch whose storage
/// buffers span `range` bytes, with `bytes_per_particle` in the largest buffer.
fn particle_limit(workgroups: u64, range: u64, bytes_per_particle: u64) -> u64 {
    let threads = workgroups * WORKGROUP_SIZE as u64;
    let table = if threads == 0 {
        0
    } else {
        1u64 << (63 - threads.leading_zeros())
    };
    (table / 2).min(range / bytes_per_particle)
}

/// Tells simulations apart in the device's timestamp list.
static NEXT_ID: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

impl<S: Dimension> GpuFluid<S> {
    /// Makes the simulation on `rd` (the main device, for drawing) from initial state, in a
    /// budget of `params.particle_count` particles.
    pub fn new(
        rd: Gd<RenderingDevice>,
        params: SimParams,
        positions: &[S::Stored],
        velocities: &[S::Stored],
    ) -> Result<Self, GpuError> {
        let count = params.particle_count as u64;
        let max = Self::max_particles(&rd);
        if count > max {
            return Err(GpuError::Device(format!(
                "{count} particles exceed this device's maximum of {max} (its compute dispatch limit and \
                 storage-buffer range)"
            )));
        }
        let buffers = Buffers::new::<S>(&rd, &params, positions, velocities).map_err(GpuError::Device)?;
        let common = CommonPasses::new(&rd, S::DIM, &buffers)?;
        let write_instances =
            compile_pass(&rd, "95_write_instances", dimension_define(S::DIM)).map_err(GpuError::Shader)?;
        let stats = Rc::new(Cell::new(StatsState::default()));
        let mut fluid = GpuFluid {
            common,
            solver_passes: HashMap::new(),
            instance_set: None,
            write_instances,
            field: None,
            buffers,
            rd,
            params,
            solver: Solver::Forces,
            iterations: 1,
            last_dispatches: 0,
            timestamp_prefix: format!(
                "sph_fluid_{}_",
                NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed)
            ),
            timed_frame: None,
            last_step_ms: None,
            profile_passes: false,
            pass_times: Vec::new(),
            stats_callback: stats_callback(&stats),
            stats,
            collider_blocks: Vec::new(),
            collider_table: Vec::new(),
            grids: GridTable::default(),
            body_slots: 0,
            pushes: Rc::new(RefCell::new(Vec::new())),
            pending: Pending::default(),
            population: Rc::new(Cell::new(PopulationState::new(positions.len()))),
            refused: PopulationCounts::default(),
            next_id: positions.len() as u32,
            appended_total: 0,
            drained: Rc::default(),
            dimension: PhantomData,
        };
        // The variant of the starting parameters now, so that a broken shader shows at once.
        fluid.prepare(Features::of(S::DIM, &params, Solver::Forces, NeighbourSearch::Hash))?;
        Ok(fluid)
    }

    /// Chooses the step (from the next frame on) and, for the position-based solver, its
    /// iterations per step.
    fn set_solver(&mut self, solver: Solver, iterations: u32) {
        self.solver = solver;
        self.iterations = iterations.max(1);
    }

    /// Uploads the parameter block (the particle count and table size stay as built).
    pub fn set_params(&mut self, mut params: SimParams) {
        params.particle_count = self.params.particle_count;
        params.table_mask = self.params.table_mask;
        params.collider_count = self.collider_blocks.len() as u32;
        params.grid_count = self.collider_blocks.iter().filter(|b| b.grid_size[0] != 0).count() as u32;
        if params != self.params {
            self.params = params;
            self.buffers.params.write(bytemuck::bytes_of(&params));
        }
    }

    /// Uploads what changed of the colliders (their table only when a shape changed, their
    /// distance grids only when another grid comes).
    pub fn set_colliders(&mut self, colliders: &[Collider<S>]) {
        let grids = GridTable::of(colliders);
        if !grids.same(&self.grids) {
            self.upload_grids(grids);
        }
        let (blocks, table) = pack_colliders(colliders, &self.grids);
        if table != self.collider_table {
            self.buffers.collider_table.write(bytemuck::cast_slice(&table));
            self.collider_table = table;
        }
        if blocks != self.collider_blocks {
            self.buffers.colliders.write(bytemuck::cast_slice(&blocks));
            self.body_slots = blocks
                .iter()
                .filter(|b| b.body != NO_BODY)
                .map(|b| b.body as usize + 1)
                .max()
                .unwrap_or(0)
                .min(MAX_COLLIDERS);
            self.collider_blocks = blocks;
            let params = self.params;
            self.set_params(params);
        }
    }

    /// Uploads `grids`' values, in a larger buffer when they outgrow it (the solver's passes,
    /// which bind it, are then compiled again on their next use). A buffer the device cannot
    /// give leaves the grids out, with an error naming its size.
    fn upload_grids(&mut self, grids: GridTable<S>) {
        let values = grids.values();
        let bytes = values.len() * 4;
        if bytes > self.buffers.distance_grids.size() as usize {
            self.solver_passes.clear();
            match StorageBuffer::zeroed(&self.rd, bytes) {
                Ok(buffer) => self.buffers.distance_grids = buffer,
                Err(why) => {
                    godot_error!(
                        "the level's distance grids ({} grids, {} MiB) do not fit on the device ({why}); \
                         the level geometry is ignored",
                        grids.len(),
                        bytes >> 20
                    );
                    self.grids = GridTable::default();
                    return;
                }
            }
        }
        if !values.is_empty() {
            self.buffers.distance_grids.write(bytemuck::cast_slice(&values));
        }
        self.grids = grids;
    }

    /// Uploads the speed-colour table (`GRADIENT_SAMPLES` RGBA entries).
    pub fn set_gradient(&mut self, colours: &[[f32; 4]]) {
        self.buffers.gradient.write(bytemuck::cast_slice(colours));
    }

    /// Where the instance pass writes: a MultiMesh buffer on the same device, with
    /// `instance_floats(DIM)` floats per particle.
    pub fn set_instance_buffer(&mut self, rid: Rid) -> Result<(), GpuError> {
        let mut all = self.buffers.bindings(false);
        all.push((Binding::Instances as u32, rid));
        self.instance_set = Some(self.write_instances.uniform_set(&all).map_err(GpuError::Device)?);
        Ok(())
    }

    /// The most particles a simulation on `rd` may have: the largest dispatch (the hash table,
    /// a power of two of at least 2N cells) must fit the device's workgroup count limit, and the
    /// largest buffer (the neighbour lists) [`STORAGE_BUFFER_RANGE`].
    pub fn max_particles(rd: &Gd<RenderingDevice>) -> u64 {
        particle_limit(
            rd.limit_get(Limit::MAX_COMPUTE_WORKGROUP_COUNT_X),
            STORAGE_BUFFER_RANGE,
            Buffers::largest_bytes_per_particle::<S>(),
        )
    }

    /// Compiles the solver passes of `features` unless done before.
    fn prepare(&mut self, features: Features) -> Result<(), GpuError> {
        if !self.solver_passes.contains_key(&features) {
            let passes = SolverPasses::new(&self.rd, features, &self.buffers)?;
            self.solver_passes.insert(features, passes);
        }
        Ok(())
    }

    /// Records `substeps` steps and, when an instance buffer is set, the instance pass; then asks
    /// for the frame's statistics, which arrive a few frames later without stalling.
    pub fn run_frame(&mut self, substeps: u32, search: NeighbourSearch) -> Result<(), GpuError> {
        let n = self.params.particle_count;
        if n == 0 {
            return Ok(());
        }
        let features = Features::of(S::DIM, &self.params, self.solver, search);
        self.prepare(features)?;
        // A new frame's maxima and overflow count; the rejected count (first word) accumulates.
        self.buffers
            .stats
            .write_at(4, &[0u8; std::mem::size_of::<FrameStatsBlock>() - 4]);
        let pushing = substeps > 0 && self.body_slots > 0;
        let (removals, runs, tallies) = self.upload_pending();
        if pushing {
            self.buffers
                .body_pushes
                .write(&vec![0u8; self.body_slots * BODY_PUSH_BYTES]);
        }
        let frame = Engine::singleton().get_process_frames();
        let timed = substeps > 0 && self.timed_frame != Some(frame);
        if timed {
            self.read_timestamps();
            self.timed_frame = Some(frame);
            self.rd.capture_timestamp(&format!("{}begin", self.timestamp_prefix));
        }
        if let Some(Ok(field)) = &mut self.field {
            field.clear();
        }
        let mut list = ComputeList::begin(&self.rd);
        self.record_pending(&mut list, removals, &runs);
        let profiled = timed && self.profile_passes;
        for step in 0..substeps {
            // Each pass of the first step between two timestamps.
            list.set_profile((profiled && step == 0).then(|| format!("{}pass ", self.timestamp_prefix)));
            self.record_step(&mut list, &self.solver_passes[&features]);
        }
        list.set_profile(None);
        if let Some(set) = &self.instance_set {
            list.dispatch(&self.write_instances, set, groups_for(n), None);
        }
        if let Some(Ok(field)) = &self.field {
            field.record(&mut list, n, self.params.max_speed);
        }
        if substeps > 0 {
            self.last_dispatches = list.dispatches();
        }
        list.end();
        if timed {
            self.rd
                .capture_timestamp(&format!("{}end {substeps}", self.timestamp_prefix));
        }
        if substeps > 0 {
            self.rd
                .buffer_get_data_async(self.buffers.stats.rid(), &self.stats_callback);
        }
        if pushing {
            self.read_body_pushes_async();
        }
        if let Some(Ok(field)) = &mut self.field {
            field.read_async(self.params.max_speed);
        }
        if substeps > 0 || removals.any() || !runs.is_empty() {
            self.read_population_async();
        }
        if tallies.iter().any(Option::is_some) {
            self.read_drained_async(tallies);
        }
        Ok(())
    }

    fn record_step(&self, list: &mut ComputeList, passes: &SolverPasses) {
        let c = &self.common;
        let n = groups_for(self.params.particle_count);
        // Brute force sorts too: the sort packs out the removed particles, and the step's
        // passes read the state in its order.
        c.predict.dispatch(list, n);
        c.scan_blocks.dispatch(list, self.params.scan_blocks);
        c.scan_totals.dispatch(list, 1);
        c.scatter.dispatch(list, n);
        c.reorder.dispatch(list, n);
        match passes {
            SolverPasses::Forces {
                density,
                forces,
                integrate,
            } => {
                density.dispatch(list, 0, n);
                forces.dispatch(list, 0, n);
                integrate.dispatch(list, 0, n);
            }
            SolverPasses::PositionBased {
                first_constraint,
                constraint,
                decide,
                correct,
                last_correct,
                integrate,
            } => {
                // Each correction writes the other side (once the device found the error within
                // bounds, the iterate only kept inside); the latest iterate ends on side
                // `iterations % 2`. Every iteration is recorded: a bound from the statistics,
                // which arrive a few frames late, left steps short of iterations and let a still
                // pool bounce.
                let iterations = self.iterations as usize;
                for k in 0..iterations {
                    let first = if k == 0 { first_constraint } else { constraint };
                    first.dispatch(list, k % 2, n);
                    if let Some(decide) = decide {
                        decide[usize::from(k > 0)].dispatch(list, 0, 1);
                    }
                    let correction = if k + 1 == iterations { last_correct } else { correct };
                    correction.dispatch(list, k % 2, n);
                }
                integrate.dispatch(list, iterations % 2, n);
            }
        }
    }
}

impl<S: Dimension> Backend<S> for GpuFluid<S> {
    fn kind(&self) -> &'static str {
        "gpu"
    }
    fn particle_count(&self) -> usize {
        self.live()
    }
    fn capacity(&self) -> usize {
        GpuFluid::capacity(self)
    }
    fn population(&self) -> PopulationCounts {
        self.population_counts()
    }
    fn room(&self) -> usize {
        GpuFluid::room(self)
    }
    fn add_particles(
        &mut self,
        positions: &[S::Vector],
        velocities: &[S::Vector],
        apart: f64,
        refused: usize,
    ) -> Range<u32> {
        self.queue_particles(positions, velocities, apart, refused)
    }
    fn remove_ids(&mut self, ranges: &[Range<u32>], tally: u64) {
        self.queue_id_removals(ranges, tally);
    }
    fn remove_inside(&mut self, shapes: &[Collider<S>], tally: Option<u64>) -> Result<(), String> {
        self.queue_removals(shapes, tally)
    }
    fn drained(&self, tally: u64) -> u64 {
        self.drained.borrow().get(&tally).copied().unwrap_or(0)
    }
    fn ids(&self) -> Vec<u32> {
        self.read_ids()
    }
    fn state(&self) -> ParticleState<S> {
        self.read_state()
    }
    fn restore(&mut self, state: &ParticleState<S>, stats: FrameStats) -> Result<(), String> {
        self.restore_state(state, stats)
    }
    fn set_params(&mut self, params: &FluidParams<S>, render: RenderSettings) {
        GpuFluid::set_params(self, sim_params(params, render, self.params.particle_count));
        self.set_solver(params.solver, params.iterations);
    }
    fn set_gradient(&mut self, colours: &[[f32; 4]]) {
        GpuFluid::set_gradient(self, colours);
    }
    fn set_colliders(&mut self, colliders: &[Collider<S>]) {
        GpuFluid::set_colliders(self, colliders);
    }
    fn take_body_pushes(&mut self) -> Vec<BodySum<S>> {
        GpuFluid::take_body_pushes(self)
    }
    fn attach_multimesh(&mut self, multimesh: Rid) -> Result<(), String> {
        let buffer = RenderingServer::singleton().multimesh_get_buffer_rd_rid(multimesh);
        if !buffer.is_valid() {
            return Err("the MultiMesh has no buffer on the rendering device".into());
        }
        self.set_instance_buffer(buffer).map_err(|e| e.to_string())
    }
    fn run_frame(&mut self, substeps: u32, search: NeighbourSearch) -> Result<(), String> {
        GpuFluid::run_frame(self, substeps, search).map_err(|e| e.to_string())
    }
    fn positions(&self) -> Vec<S::Vector> {
        self.read_vectors(&self.buffers.positions)
    }
    fn velocities(&self) -> Vec<S::Vector> {
        self.read_vectors(&self.buffers.velocities)
    }
    fn densities(&self) -> Vec<[f32; 2]> {
        GpuFluid::densities(self)
    }
    fn last_step_ms(&self) -> Option<f64> {
        self.last_step_ms
    }
    fn frame_stats(&self) -> FrameStats {
        let mut stats = self.stats.get().frame;
        // Without a stop on the device every iteration runs.
        if self.solver == Solver::PositionBased && self.params.max_density_error <= 0.0 {
            stats.max_iterations = self.iterations;
        }
        stats
    }
    fn rejected_count(&self) -> u64 {
        self.stats.get().rejected
    }
    fn set_pass_profiling(&mut self, on: bool) {
        self.profile_passes = on;
    }
    fn pass_times(&self) -> Vec<(String, f64)> {
        self.pass_times.clone()
    }
    fn last_dispatches(&self) -> u32 {
        self.last_dispatches
    }
    fn set_field(&mut self, grid: Option<FieldGrid<S>>) {
        if grid.is_some() && self.field.is_none() {
            let made = FieldPass::new(&self.rd, &self.buffers).map_err(|e| e.to_string());
            if let Err(e) = &made {
                godot_error!("the fluid's field cannot be built on the GPU: {e}");
            }
            self.field = Some(made);
        }
        if let Some(Ok(field)) = &mut self.field {
            field.set_grid(grid);
        }
    }
    fn field(&self) -> Option<Rc<FluidField<S>>> {
        self.field.as_ref()?.as_ref().ok()?.latest()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sph_core::{Space, Space2, Space3, MAX_SPAWN_COUNT};

    /// The limit is the lower of the dispatch's and the largest buffer's: a device of 65535
    /// workgroups (lavapipe, many GPUs) runs 1048576 in both dimensions; one of 2^31 - 1
    /// (NVIDIA) is held by the spawner's cap in 2D and by the neighbour lists' 640 bytes per
    /// particle in 3D; a 128 MiB range holds 3D at 209715.
    #[test]
    fn the_particle_limit_is_the_lower_of_the_dispatch_and_the_largest_buffer() {
        let bytes2 = Buffers::largest_bytes_per_particle::<Space2>();
        let bytes3 = Buffers::largest_bytes_per_particle::<Space3>();
        assert_eq!(bytes2, 4 * Space2::MAX_NEIGHBOURS as u64);
        assert_eq!(bytes3, 640);
        assert_eq!(particle_limit(65535, STORAGE_BUFFER_RANGE, bytes2), 1 << 20);
        assert_eq!(particle_limit(65535, STORAGE_BUFFER_RANGE, bytes3), 1 << 20);
        let nvidia = (1u64 << 31) - 1;
        assert!(particle_limit(nvidia, STORAGE_BUFFER_RANGE, bytes2) > MAX_SPAWN_COUNT);
        assert_eq!(particle_limit(nvidia, STORAGE_BUFFER_RANGE, bytes3), 1_677_721);
        assert_eq!(particle_limit(nvidia, 1 << 27, bytes3), 209_715);
    }
}
