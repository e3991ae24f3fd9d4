//! The step as an ordered list of compute passes, in 2D and 3D (the file names in
//! `shaders/fluid/` follow the same order, compiled with the dimension as `DIM`): predict (and
//! the counting sort's count) -> hash (scan, scatter, reorder) -> density -> forces -> integrate
//! (which clears the counts for the next step), then write instances for drawing. State stays on the GPU; reading it back happens
//! only when asked for.

use glam::DVec3;
use godot::classes::rendering_device::Limit;
use godot::classes::{Engine, RenderingDevice, RenderingServer};
use godot::prelude::*;
use sph_core::{
    BodySum, Collider, FluidParams, NeighbourSearch, Solver, MAX_COLLIDERS, MAX_COLLIDER_VERTICES, NO_BODY,
};

use std::cell::{Cell, RefCell};
use std::collections::HashMap;
use std::marker::PhantomData;
use std::rc::Rc;

use super::{sim_params, Backend, Dimension, FrameStats, RenderSettings};

use crate::gpu::device::{bindings, groups_for, ComputeList, ComputePipeline, StorageBuffer, UniformSet};
use crate::gpu::layout::{
    Binding, ColliderBlock, FrameStatsBlock, SimParams, BODY_PUSH_CHANNELS, GRADIENT_SAMPLES, PUSH_QUANTUM_FRACTION,
    SCAN_BLOCK, WORKGROUP_SIZE,
};
use crate::gpu::source::{ExpandedSource, ShaderError};

/// Environment variable naming a pass (e.g. `10_predict`) to make fail to compile: tests use it
/// to prove the CPU fallback.
pub const SHADER_FAULT_VARIABLE: &str = "SPH_FLUID_INJECT_SHADER_FAULT";

/// A pass with its uniform set (the set first, so that it drops before its pipeline).
struct Pass {
    set: UniformSet,
    pipeline: ComputePipeline,
}

impl Pass {
    fn new(rd: &Gd<RenderingDevice>, file: &str, dim: usize, bindings: &[(u32, Rid)]) -> Result<Self, GpuError> {
        let pipeline = compile_pass(rd, file, dimension_define(dim)).map_err(GpuError::Shader)?;
        let set = pipeline.uniform_set(bindings).map_err(GpuError::Device)?;
        Ok(Pass { set, pipeline })
    }

    fn dispatch(&self, list: &mut ComputeList, groups: u32) {
        list.dispatch(&self.pipeline, &self.set, groups, None);
    }
}

/// The passes every variant shares: prediction with the counting sort's count, and the rest of
/// the hash's counting sort.
struct CommonPasses {
    predict: Pass,
    scan_blocks: Pass,
    scan_totals: Pass,
    scatter: Pass,
    reorder: Pass,
}

impl CommonPasses {
    fn new(rd: &Gd<RenderingDevice>, dim: usize, buffers: &Buffers) -> Result<Self, GpuError> {
        let hash = buffers.bindings(NeighbourSearch::Hash, false);
        let pass = |file: &str| Pass::new(rd, file, dim, &hash);
        Ok(CommonPasses {
            predict: pass("10_predict")?,
            scan_blocks: pass("30_scan_blocks")?,
            scan_totals: pass("32_scan_totals")?,
            scatter: pass("40_scatter")?,
            reorder: pass("60_reorder")?,
        })
    }
}

/// The define that compiles a pass for `dim` dimensions.
fn dimension_define(dim: usize) -> Vec<(&'static str, String)> {
    vec![("DIM", dim.to_string())]
}

/// Compiles `shaders/fluid/<file>.glsl` with `defines`.
fn compile_pass(
    rd: &Gd<RenderingDevice>,
    file: &str,
    mut defines: Vec<(&'static str, String)>,
) -> Result<ComputePipeline, ShaderError> {
    // Fault injection for tests of the fallback: the pass named by this variable gets a
    // malformed macro, a preprocessor error on its `#version` line, so the real error path runs.
    if std::env::var(SHADER_FAULT_VARIABLE).is_ok_and(|v| v == file) {
        defines.push(("SPH_FLUID_INJECTED_FAULT(", String::new()));
    }
    ComputePipeline::new(rd, &ExpandedSource::embedded(&format!("fluid/{file}.glsl"), &defines)?)
}

/// The step a frame runs and how it is compiled. A feature that is off is compiled out of the
/// hot loop, so it costs nothing; each variant is compiled on first use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Features {
    /// Axes: 2 or 3.
    pub dim: usize,
    /// Force-based SPH or the position-based solver.
    pub solver: Solver,
    /// Spatial hash or brute force.
    pub search: NeighbourSearch,
    /// Near density and near pressure (off when the near-pressure multiplier is 0, and in the
    /// position-based solver, which has none).
    pub near_pressure: bool,
    /// Viscosity (off when its strength is 0).
    pub viscosity: bool,
    /// Hash mode over a dense grid (when the tank's grid fits the table): row walks.
    pub dense_grid: bool,
    /// Colliders in the scene (the passes that move particles sweep against them).
    pub colliders: bool,
}

impl Features {
    /// The variant `params` need.
    pub fn of(dim: usize, params: &SimParams, solver: Solver, search: NeighbourSearch) -> Self {
        Features {
            dim,
            solver,
            search,
            near_pressure: solver == Solver::Forces && params.near_pressure_multiplier != 0.0,
            viscosity: params.viscosity_strength != 0.0,
            dense_grid: search == NeighbourSearch::Hash && params.grid_size[0] != 0,
            colliders: params.collider_count > 0,
        }
    }

    fn defines(self) -> Vec<(&'static str, String)> {
        let flag = |on: bool| u32::from(on).to_string();
        let mut defines = dimension_define(self.dim);
        defines.extend([
            ("NEIGHBOUR_SEARCH_HASH", flag(self.search == NeighbourSearch::Hash)),
            ("NEAR_PRESSURE", flag(self.near_pressure)),
            ("VISCOSITY", flag(self.viscosity)),
            ("DENSE_GRID", flag(self.dense_grid)),
            ("COLLIDERS", flag(self.colliders)),
        ]);
        defines
    }
}

/// A pass of one variant with its uniform set, or its two sets where it reads the
/// position-based iterate (one per side of the ping-pong). The sets come first so that they
/// drop before the pipeline they were made for.
struct VariantPass {
    sets: Vec<UniformSet>,
    pipeline: ComputePipeline,
}

impl VariantPass {
    fn new(
        rd: &Gd<RenderingDevice>,
        file: &str,
        defines: Vec<(&'static str, String)>,
        bindings: &[Vec<(u32, Rid)>],
    ) -> Result<Self, GpuError> {
        let pipeline = compile_pass(rd, file, defines).map_err(GpuError::Shader)?;
        let sets = bindings
            .iter()
            .map(|b| pipeline.uniform_set(b))
            .collect::<Result<_, _>>()
            .map_err(GpuError::Device)?;
        Ok(VariantPass { sets, pipeline })
    }

    /// Records the pass over `groups` workgroups with the set of `side`.
    fn dispatch(&self, list: &mut ComputeList, side: usize, groups: u32) {
        list.dispatch(&self.pipeline, &self.sets[side.min(self.sets.len() - 1)], groups, None);
    }
}

/// The solver passes of one variant, those that depend on the features.
// A handful of these live in a map for the simulation's life: their size does not matter.
#[allow(clippy::large_enum_variant)]
enum SolverPasses {
    /// Density, forces (the seed's eqs. 1-8), then the move.
    Forces {
        density: VariantPass,
        forces: VariantPass,
        integrate: VariantPass,
    },
    /// Per iteration the constraint (the first one walks the cells and writes the neighbour
    /// lists, the others walk the lists), then the correction (ping-pong; the last one also
    /// writes the velocities); then the integrate pass with viscosity.
    PositionBased {
        first_constraint: VariantPass,
        constraint: VariantPass,
        correct: VariantPass,
        last_correct: VariantPass,
        integrate: VariantPass,
    },
}

impl SolverPasses {
    fn new(rd: &Gd<RenderingDevice>, features: Features, buffers: &Buffers) -> Result<Self, GpuError> {
        let plain = [buffers.bindings(features.search, false)];
        let sides = [
            buffers.bindings(features.search, false),
            buffers.bindings(features.search, true),
        ];
        let pass = |file: &str, bindings: &[Vec<(u32, Rid)>]| VariantPass::new(rd, file, features.defines(), bindings);
        let with = |name: &'static str| {
            let mut defines = features.defines();
            defines.push((name, "1".to_owned()));
            defines
        };
        Ok(match features.solver {
            Solver::Forces => SolverPasses::Forces {
                density: pass("70_density", &plain)?,
                forces: pass("80_forces", &plain)?,
                integrate: pass("90_integrate", &plain)?,
            },
            Solver::PositionBased => SolverPasses::PositionBased {
                first_constraint: pass("72_pbf_constraint", &sides)?,
                constraint: VariantPass::new(rd, "72_pbf_constraint", with("NEIGHBOURS_FROM_LIST"), &sides)?,
                correct: pass("74_pbf_correct", &sides)?,
                last_correct: VariantPass::new(rd, "74_pbf_correct", with("LAST_ITERATION"), &sides)?,
                integrate: pass("94_pbf_integrate", &sides)?,
            },
        })
    }
}

/// Particle state and scratch buffers.
struct Buffers {
    params: StorageBuffer,
    positions: StorageBuffer,
    velocities: StorageBuffer,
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
    sorted_ids: StorageBuffer,
    sorted_cells: StorageBuffer,
    identity_ids: StorageBuffer,
    densities: StorageBuffer,
    lambdas: StorageBuffer,
    corrected: StorageBuffer,
    neighbour_lists: StorageBuffer,
    neighbour_counts: StorageBuffer,
    gradient: StorageBuffer,
    stats: StorageBuffer,
    colliders: StorageBuffer,
    collider_table: StorageBuffer,
    body_pushes: StorageBuffer,
    ball_fraction: StorageBuffer,
}

impl Buffers {
    /// The buffers of `positions.len()` particles of `S` (`max_neighbours` list entries each).
    fn new<S: Dimension>(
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
        })
    }

    /// Every binding of set 0; the neighbour-search view is the sorted copy in hash mode and the
    /// id-ordered state itself in brute-force mode. `flipped` swaps the view's positions with
    /// the buffer the position-based correction writes (the other side of its ping-pong).
    fn bindings(&self, search: NeighbourSearch, flipped: bool) -> Vec<(u32, Rid)> {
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
        ])
    }
}

/// Bytes of one body slot's push sums: `BODY_PUSH_CHANNELS` 64-bit sums.
const BODY_PUSH_BYTES: usize = BODY_PUSH_CHANNELS as usize * 8;

/// The colliders as the GPU reads them: the blocks and the shared table of polygon vertices and
/// hull planes.
fn pack_colliders<S: Dimension>(colliders: &[Collider<S>]) -> (Vec<ColliderBlock>, Vec<[f32; 4]>) {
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
                first_entry: first as u32,
                entry_count: (table.len() - first) as u32,
                body: c.body,
            })
        })
        .collect();
    (blocks, table)
}

/// The body slots' sums of a readback, in fluid units: the fixed-point sums times their quanta
/// (`quantum` for the impulse, `quantum * h` for the angular impulse, `quantum / mass` for the
/// velocities).
fn decode_pushes<S: Dimension>(bytes: &[u8], quantum: f64, h: f64, mass: f64) -> Vec<BodySum<S>> {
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

/// What the asynchronous statistics readbacks have brought so far.
#[derive(Clone, Copy, Debug, Default)]
struct StatsState {
    /// The latest frame's statistics.
    frame: FrameStats,
    /// The GPU's rejected count (mod 2^32) at the latest readback.
    rejected_word: u32,
    /// The rejected count widened to 64 bits: the sum of the word's wrapping differences
    /// between readbacks (a frame rejects fewer than 2^32 particle-substeps).
    rejected: u64,
}

impl StatsState {
    /// Takes a readback of the statistics block.
    fn record(&mut self, block: FrameStatsBlock) {
        self.rejected += block.rejected.wrapping_sub(self.rejected_word) as u64;
        self.rejected_word = block.rejected;
        self.frame = FrameStats {
            max_speed: f32::from_bits(block.max_speed_bits) as f64,
            max_acceleration: f32::from_bits(block.max_acceleration_bits) as f64,
            list_overflows: block.list_overflows,
        };
    }
}

/// The fluid of dimension `S` on the main RenderingDevice (the one that draws). Fields drop in
/// order: uniform sets and pipelines, then buffers.
pub struct GpuFluid<S: Dimension> {
    common: CommonPasses,
    solver_passes: HashMap<Features, SolverPasses>,
    instance_set: Option<UniformSet>,
    write_instances: ComputePipeline,
    buffers: Buffers,
    rd: Gd<RenderingDevice>,
    params: SimParams,
    solver: Solver,
    iterations: u32,
    last_search: NeighbourSearch,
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
    body_slots: usize,
    /// The body pushes the readbacks brought since the last `take_body_pushes`.
    pushes: Rc<RefCell<Vec<BodySum<S>>>>,
    dimension: PhantomData<S>,
}

/// Tells simulations apart in the device's timestamp list.
static NEXT_ID: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

impl<S: Dimension> GpuFluid<S> {
    /// Makes the simulation on `rd` (the main device, for drawing) from initial state.
    pub fn new(
        rd: Gd<RenderingDevice>,
        params: SimParams,
        positions: &[S::Stored],
        velocities: &[S::Stored],
    ) -> Result<Self, GpuError> {
        let count = positions.len() as u64;
        let max = Self::max_particles(&rd);
        if count > max {
            return Err(GpuError::Device(format!(
                "{count} particles exceed this device's maximum of {max} (its compute dispatch limit)"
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
            buffers,
            rd,
            params,
            solver: Solver::Forces,
            iterations: 1,
            last_search: NeighbourSearch::Hash,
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
            body_slots: 0,
            pushes: Rc::new(RefCell::new(Vec::new())),
            dimension: PhantomData,
        };
        // The variant of the starting parameters now, so that a broken shader shows at once.
        fluid.prepare(Features::of(S::DIM, &params, Solver::Forces, NeighbourSearch::Hash))?;
        Ok(fluid)
    }

    /// Number of particles.
    fn len(&self) -> usize {
        self.params.particle_count as usize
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
        if params != self.params {
            self.params = params;
            self.buffers.params.write(bytemuck::bytes_of(&params));
        }
    }

    /// Uploads what changed of the colliders (their table only when a shape changed).
    pub fn set_colliders(&mut self, colliders: &[Collider<S>]) {
        let (blocks, table) = pack_colliders(colliders);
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

    /// Sums the frame's body pushes from zero and asks for them back (they arrive a few frames
    /// later, without a stall), in the units of the frame's parameters.
    fn read_body_pushes_async(&mut self) {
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
    fn take_body_pushes(&mut self) -> Vec<BodySum<S>> {
        std::mem::take(&mut *self.pushes.borrow_mut())
    }

    /// Uploads the speed-colour table (`GRADIENT_SAMPLES` RGBA entries).
    pub fn set_gradient(&mut self, colours: &[[f32; 4]]) {
        self.buffers.gradient.write(bytemuck::cast_slice(colours));
    }

    /// Where the instance pass writes: a MultiMesh buffer on the same device, with
    /// `instance_floats(DIM)` floats per particle.
    pub fn set_instance_buffer(&mut self, rid: Rid) -> Result<(), GpuError> {
        let mut all = self.buffers.bindings(NeighbourSearch::Hash, false);
        all.push((Binding::Instances as u32, rid));
        self.instance_set = Some(self.write_instances.uniform_set(&all).map_err(GpuError::Device)?);
        Ok(())
    }

    /// The most particles a simulation on `rd` may have: the largest dispatch (the hash table,
    /// a power of two of at least 2N cells) must fit the device's workgroup count limit.
    pub fn max_particles(rd: &Gd<RenderingDevice>) -> u64 {
        let threads = rd.limit_get(Limit::MAX_COMPUTE_WORKGROUP_COUNT_X) * WORKGROUP_SIZE as u64;
        let table = if threads == 0 {
            0
        } else {
            1u64 << (63 - threads.leading_zeros())
        };
        table / 2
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
        let mut list = ComputeList::begin(&self.rd);
        let profiled = timed && self.profile_passes;
        for step in 0..substeps {
            // Each pass of the first step between two timestamps.
            list.set_profile((profiled && step == 0).then(|| format!("{}pass ", self.timestamp_prefix)));
            self.record_step(&mut list, &self.solver_passes[&features], search);
        }
        list.set_profile(None);
        if let Some(set) = &self.instance_set {
            list.dispatch(&self.write_instances, set, groups_for(n), None);
        }
        if substeps > 0 {
            self.last_dispatches = list.dispatches();
        }
        list.end();
        if timed {
            self.rd
                .capture_timestamp(&format!("{}end {substeps}", self.timestamp_prefix));
        }
        self.last_search = search;
        if substeps > 0 {
            self.rd
                .buffer_get_data_async(self.buffers.stats.rid(), &self.stats_callback);
        }
        if pushing {
            self.read_body_pushes_async();
        }
        Ok(())
    }

    fn record_step(&self, list: &mut ComputeList, passes: &SolverPasses, search: NeighbourSearch) {
        let c = &self.common;
        let n = groups_for(self.params.particle_count);
        // Predict counts the cells in brute-force mode too (a few atomics): the integrate pass
        // clears the counts either way, and a switch to hashing finds them right.
        c.predict.dispatch(list, n);
        match search {
            NeighbourSearch::Hash => {
                c.scan_blocks.dispatch(list, self.params.scan_blocks);
                c.scan_totals.dispatch(list, 1);
                c.scatter.dispatch(list, n);
                c.reorder.dispatch(list, n);
            }
            // Brute force reads the id-ordered state directly: nothing to sort.
            NeighbourSearch::BruteForce => {}
        }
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
                correct,
                last_correct,
                integrate,
            } => {
                // Each correction writes the other side; the latest iterate ends on side
                // `iterations % 2`.
                let iterations = self.iterations as usize;
                for k in 0..iterations {
                    let first = if k == 0 { first_constraint } else { constraint };
                    first.dispatch(list, k % 2, n);
                    let correction = if k + 1 == iterations { last_correct } else { correct };
                    correction.dispatch(list, k % 2, n);
                }
                integrate.dispatch(list, iterations % 2, n);
            }
        }
    }

    fn read_timestamps(&mut self) {
        let mut begin = None;
        // The time of the timestamp before a pass's.
        let mut previous = None;
        let mut passes = Vec::new();
        for i in 0..self.rd.get_captured_timestamps_count() {
            let name = self.rd.get_captured_timestamp_name(i).to_string();
            let Some(what) = name.strip_prefix(&self.timestamp_prefix) else {
                continue;
            };
            let time = self.rd.get_captured_timestamp_gpu_time(i);
            if let (Some(pass), Some(previous)) = (what.strip_prefix("pass "), previous) {
                passes.push((pass.to_owned(), time.saturating_sub(previous) as f64 / 1.0e6));
            }
            previous = Some(time);
            if what == "begin" {
                begin = Some(time);
            } else if let (Some(begin), Some(Ok(substeps))) = (begin, what.strip_prefix("end ").map(str::parse::<u32>))
            {
                // Godot reports GPU timestamps in nanoseconds.
                self.last_step_ms = Some(time.saturating_sub(begin) as f64 / 1.0e6 / substeps.max(1) as f64);
            }
        }
        self.pass_times = passes;
    }

    /// Stored vectors of every particle, by slot of `buffer` (a readback).
    fn read_vectors(&self, buffer: &StorageBuffer) -> Vec<S::Vector> {
        let bytes = buffer.read();
        let used = self.len() * std::mem::size_of::<S::Stored>();
        bytemuck::pod_collect_to_vec::<u8, S::Stored>(&bytes.as_slice()[..used])
            .into_iter()
            .map(S::load)
            .collect()
    }

    /// `[density, near density]` by particle id, as of the last step (a readback).
    pub fn densities(&self) -> Vec<[f32; 2]> {
        let bytes = self.buffers.densities.read();
        let by_slot = bytemuck::pod_collect_to_vec::<u8, [f32; 2]>(&bytes.as_slice()[..self.len() * 8]);
        let ids_buffer = match self.last_search {
            NeighbourSearch::Hash => &self.buffers.sorted_ids,
            NeighbourSearch::BruteForce => &self.buffers.identity_ids,
        };
        let bytes = ids_buffer.read();
        let ids = bytemuck::pod_collect_to_vec::<u8, u32>(&bytes.as_slice()[..self.len() * 4]);
        let mut by_id = vec![[0.0; 2]; self.len()];
        for (slot, &id) in ids.iter().enumerate() {
            by_id[id as usize] = by_slot[slot];
        }
        by_id
    }
}

impl<S: Dimension> Backend<S> for GpuFluid<S> {
    fn kind(&self) -> &'static str {
        "gpu"
    }
    fn particle_count(&self) -> usize {
        self.len()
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
        self.stats.get().frame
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
}

/// The callback of the asynchronous stats readback: keeps the latest statistics in `cell` and
/// widens the rejected count.
fn stats_callback(cell: &Rc<Cell<StatsState>>) -> Callable {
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
