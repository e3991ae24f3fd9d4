//! The simulation backends the nodes drive, in 2D and 3D: the GPU pipeline, the CPU reference
//! solver as the fallback, the factory that picks one, the driver that runs it frame by frame,
//! and the state a simulation is saved as and continues from. Nothing here knows about nodes.

pub mod cpu_fluid;
pub mod driver;
pub mod gpu;
pub mod state;

use glam::{DVec2, DVec3};
use godot::classes::RenderingServer;
use godot::prelude::*;
use std::ops::Range;
use std::rc::Rc;

use sph_core::{BodySum, Collider, FieldGrid, FluidField};
use sph_core::{
    FluidParams, NeighbourSearch, ParticleState, PopulationCounts, Space, Space2, Space3, SpawnData, MAX_SPAWN_COUNT,
};

use crate::sim::gpu::layout::{SimParams, SCAN_BLOCK};
use cpu_fluid::CpuFluid;
use gpu::GpuFluid;

/// A dimension as the GPU stores it: what the generic pipeline needs beyond [`Space`].
pub trait Dimension: Space + PartialEq {
    /// A vector in a GPU buffer: `vec2` in 2D, `vec4` in 3D (never `vec3`, whose std430
    /// alignment of 16 bytes for 12 was the report's 3D bug).
    type Stored: bytemuck::Pod + Default + std::fmt::Debug;

    /// A vector as stored (f32, the unused lane 0).
    fn store(v: Self::Vector) -> Self::Stored;

    /// A stored vector back in f64.
    fn load(v: Self::Stored) -> Self::Vector;

    /// Most particles the GPU may hand to the CPU solver when it cannot run them: about what
    /// the CPU runs in a 60 Hz frame of the realtime preset on four cores (two shared cores ran
    /// 4096 in 13 ms per frame in 2D, 4096 in 82 ms in 3D). A larger scene fails with an error
    /// instead of freezing the game.
    const CPU_FALLBACK_MAX: usize;
}

impl Dimension for Space2 {
    type Stored = [f32; 2];

    fn store(v: DVec2) -> [f32; 2] {
        [v.x as f32, v.y as f32]
    }

    fn load(v: [f32; 2]) -> DVec2 {
        DVec2::new(v[0] as f64, v[1] as f64)
    }

    const CPU_FALLBACK_MAX: usize = 16384;
}

impl Dimension for Space3 {
    type Stored = [f32; 4];

    fn store(v: DVec3) -> [f32; 4] {
        [v.x as f32, v.y as f32, v.z as f32, 0.0]
    }

    fn load(v: [f32; 4]) -> DVec3 {
        DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
    }

    const CPU_FALLBACK_MAX: usize = 4096;
}

/// A vector of the dimension as a `vec4` field of the parameter block (unused lanes 0).
fn lanes<S: Space>(v: S::Vector) -> [f32; 4] {
    let mut out = [0.0; 4];
    for (axis, lane) in out.iter_mut().enumerate().take(S::DIM) {
        *lane = v[axis] as f32;
    }
    out
}

/// Drawing settings that the instance pass needs beside the physics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Drawn radius of a particle (units).
    pub particle_size: f32,
    /// Speed mapped to the end of the colour gradient (units/s).
    pub speed_range: f32,
}

/// The parameter block of a step, as the shaders read it.
pub fn sim_params<S: Space>(p: &FluidParams<S>, render: RenderSettings, particle_count: u32) -> SimParams {
    let (grid_min, grid_size) = dense_grid(p, particle_count);
    let table = sph_core::table_size(particle_count as usize);
    // The cells' keys, then the removed particles' key after them.
    let scanned_keys = if grid_size[0] == 0 {
        table
    } else {
        grid_size.iter().product()
    } + 1;
    SimParams {
        gravity: lanes::<S>(p.gravity),
        bounds_min: lanes::<S>(p.bounds_min),
        bounds_max: lanes::<S>(p.bounds_max),
        interaction_point: lanes::<S>(p.interaction_point),
        smoothing_radius: p.smoothing_radius as f32,
        target_density: p.target_density as f32,
        pressure_multiplier: p.pressure_multiplier as f32,
        near_pressure_multiplier: p.near_pressure_multiplier as f32,
        viscosity_strength: p.viscosity_strength as f32,
        acceleration_scale: p.acceleration_scale as f32,
        particle_mass: p.particle_mass as f32,
        collision_damping: p.collision_damping as f32,
        time_step: p.time_step as f32,
        interaction_radius: p.interaction_radius as f32,
        interaction_strength: p.interaction_strength as f32,
        particle_size: render.particle_size,
        speed_range: render.speed_range,
        max_speed: p.max_speed as f32,
        relaxation: (p.relaxation / (p.smoothing_radius * p.smoothing_radius)) as f32,
        particle_count,
        scan_blocks: scanned_keys.div_ceil(SCAN_BLOCK),
        table_mask: table - 1,
        scanned_keys,
        grid_min,
        grid_size,
        // The backend counts its own colliders (and their grids).
        collider_count: 0,
        collision_friction: p.collision_friction as f32,
        wall_fill: p.wall_fill as f32,
        max_density_error: p.max_density_error as f32,
        open_bounds: u32::from(p.open_bounds),
        grid_count: 0,
        min_pair_distance: sph_core::solver::min_pair_distance(p) as f32,
        padding_2: 0,
        padding_3: 0,
    }
}

/// The dense grid over the tank for cells of `p.smoothing_radius`, with one cell of margin on
/// every side: its lower corner cell and its size (1 on the axes the dimension has not), or
/// size 0 when it has more cells than the hash table of `particle_count` particles (a big tank
/// with few particles) and the cells are hashed instead. A dense grid has no key collisions,
/// and its rows of cells along x are contiguous in the sorted order, so a neighbour walk is
/// three (nine) runs instead of nine (27) cells.
fn dense_grid<S: Space>(p: &FluidParams<S>, particle_count: u32) -> ([i32; 4], [u32; 4]) {
    let h = p.smoothing_radius;
    let (mut lo, mut size) = ([0i32; 4], [1u32; 4]);
    let table = sph_core::table_size(particle_count as usize) as f64;
    let mut cells = 1.0;
    for axis in 0..S::DIM {
        let first = (p.bounds_min[axis] / h).floor() - 1.0;
        let last = (p.bounds_max[axis] / h).floor() + 1.0;
        if !(first.abs() < 1.0e9 && last.abs() < 1.0e9) {
            return ([0; 4], [0; 4]);
        }
        cells *= last - first + 1.0;
        lo[axis] = first as i32;
        size[axis] = (last - first + 1.0) as u32;
    }
    if cells > table {
        return ([0; 4], [0; 4]);
    }
    (lo, size)
}

/// What a backend saw in a recent frame, for the adaptive substeps.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Largest particle speed (units/s).
    pub max_speed: f64,
    /// Largest particle acceleration, gravity included (units/s^2).
    pub max_acceleration: f64,
    /// Particle-substeps whose neighbours did not all fit their list (the later passes of that
    /// substep left the extra ones out).
    pub list_overflows: u32,
    /// Position-based solver: the most constraint iterations (corrections) a substep of the
    /// frame ran (fewer than `iterations` where `max_density_error` stopped them; 0 for the
    /// force solver).
    pub max_iterations: u32,
}

/// What a node needs from a simulation, whichever device runs it.
pub trait Backend<S: Dimension> {
    /// `"gpu"` or `"cpu"`.
    fn kind(&self) -> &'static str;
    /// Live particles (on the GPU as of its latest readback, a few frames old).
    fn particle_count(&self) -> usize;
    /// The budget: slots allocated.
    fn capacity(&self) -> usize;
    /// What came and went since the start (on the GPU as of its latest readback).
    fn population(&self) -> PopulationCounts;
    /// Free slots for particles asked for from now on: the budget less the live particles and
    /// those asked for that are not counted yet (on the GPU, until a readback counts them).
    fn room(&self) -> usize;
    /// Appends particles before the next frame's steps; those beyond the budget, and with
    /// `apart` above 0 those closer than it to the water as of the last step
    /// (`sph_core::placement`), are dropped and counted, as are `refused` more that the call
    /// asked for and the driver dropped. Returns the ids of the queued ones (consecutive; a
    /// dropped particle's id is never given to another).
    fn add_particles(
        &mut self,
        positions: &[S::Vector],
        velocities: &[S::Vector],
        apart: f64,
        refused: usize,
    ) -> Range<u32>;
    /// Removes the particles inside `shapes` before the next frame's steps (an error where the
    /// backend cannot test a shape), counting them in `tally`'s total ([`Backend::drained`])
    /// when there is one.
    fn remove_inside(&mut self, shapes: &[Collider<S>], tally: Option<u64>) -> Result<(), String>;
    /// Removes the particles whose ids are in `ranges` before the next frame's steps (after
    /// the shapes of [`Backend::remove_inside`]), counting them in `tally`'s total.
    fn remove_ids(&mut self, ranges: &[Range<u32>], tally: u64);
    /// Particles removed through the shapes (or ids) of `tally` since the start (on the GPU as of its
    /// latest readback).
    fn drained(&self, tally: u64) -> u64;
    /// The live particles' ids, ascending: the order of [`Backend::positions`].
    fn ids(&self) -> Vec<u32>;
    /// The live particles now, in id order, with their population (a readback on the GPU);
    /// what was queued for the next frame is not in it.
    fn state(&self) -> ParticleState<S>;
    /// Continues from `state` in this backend's budget, with `stats` as the latest frame's
    /// statistics, dropping what was queued for the next frame; or refuses it, naming what is
    /// wrong, and changes nothing.
    fn restore(&mut self, state: &ParticleState<S>, stats: FrameStats) -> Result<(), String>;
    /// Takes the parameters for the next frames.
    fn set_params(&mut self, params: &FluidParams<S>, render: RenderSettings);
    /// Takes the speed-colour table (`GRADIENT_SAMPLES` RGBA entries).
    fn set_gradient(&mut self, colours: &[[f32; 4]]);
    /// Takes the colliders for the next frames (at most `MAX_COLLIDERS`, whose tables fit
    /// `MAX_COLLIDER_VERTICES`: the node keeps to both).
    fn set_colliders(&mut self, colliders: &[Collider<S>]);
    /// What the fluid gave each body slot since the last call (on the GPU as of its latest
    /// readbacks, a few frames late), in fluid units; the sums start again.
    fn take_body_pushes(&mut self) -> Vec<BodySum<S>>;
    /// Draws into this MultiMesh (transforms of the dimension with colours, one instance per
    /// particle).
    fn attach_multimesh(&mut self, multimesh: Rid) -> Result<(), String>;
    /// Advances `substeps` substeps and updates the MultiMesh; an error stops the simulation.
    fn run_frame(&mut self, substeps: u32, search: NeighbourSearch) -> Result<(), String>;
    /// Positions in id order.
    fn positions(&self) -> Vec<S::Vector>;
    /// Velocities in id order.
    fn velocities(&self) -> Vec<S::Vector>;
    /// `[density, near density]` in id order, as of the last step.
    fn densities(&self) -> Vec<[f32; 2]>;
    /// Milliseconds per substep in the last measured frame, if known.
    fn last_step_ms(&self) -> Option<f64>;
    /// The latest known frame statistics (on the GPU a few frames old: no stall to get them).
    fn frame_stats(&self) -> FrameStats;
    /// Particle-substeps rejected because their new state was not finite, since the start (on
    /// the GPU as of the latest statistics, a few frames old).
    fn rejected_count(&self) -> u64;
    /// Compute dispatches the last frame with substeps recorded (0 on the CPU).
    fn last_dispatches(&self) -> u32 {
        0
    }
    /// Times each pass of one step per frame from the next frame on (the GPU; the CPU has no
    /// passes to time).
    fn set_pass_profiling(&mut self, _on: bool) {}
    /// The passes of the first step of the last profiled frame, in order, with their GPU
    /// milliseconds (empty while profiling is off or its timestamps have not arrived).
    fn pass_times(&self) -> Vec<(String, f64)> {
        Vec::new()
    }
    /// Builds the gameplay field over `grid` after each frame from the next one on, or no
    /// longer (`None`).
    fn set_field(&mut self, grid: Option<FieldGrid<S>>);
    /// The latest field while it is built: on the GPU a few frames old (read back without a
    /// stall; `None` until the first arrives), on the CPU the last frame's.
    fn field(&self) -> Option<Rc<FluidField<S>>>;
}

/// The most particles a simulation of `S` can have here: on the GPU what the device's dispatch
/// limit and the storage-buffer range allow ([`GpuFluid::max_particles`]), on the CPU (or without a
/// device) what a spawner allows.
pub fn max_particles<S: Dimension>(force_cpu: bool) -> u64 {
    if force_cpu {
        return MAX_SPAWN_COUNT;
    }
    RenderingServer::singleton()
        .get_rendering_device()
        .map_or(MAX_SPAWN_COUNT, |rd| {
            GpuFluid::<S>::max_particles(&rd).min(MAX_SPAWN_COUNT)
        })
}

/// The most particles a budget chosen for the user may hold: [`max_particles`], or where no
/// GPU runs the node, what the CPU takes over ([`Dimension::CPU_FALLBACK_MAX`]).
pub fn default_max_particles<S: Dimension>(force_cpu: bool) -> usize {
    let device = RenderingServer::singleton().get_rendering_device().is_some();
    match force_cpu || device {
        true => max_particles::<S>(force_cpu) as usize,
        false => S::CPU_FALLBACK_MAX,
    }
}

/// A backend, and why the GPU could not run it when it is the CPU's.
pub type Made<S> = (Box<dyn Backend<S>>, Option<String>);

/// A backend for `data` in a budget of `capacity` particles (at least the spawned): the GPU
/// pipeline on the main RenderingDevice where it can run, else the f64 CPU solver, with the
/// reason the GPU could not be used; an error where the GPU cannot run it and the budget is
/// more than the CPU runs in a frame ([`Dimension::CPU_FALLBACK_MAX`]).
pub fn create_backend<S: Dimension>(
    params: &FluidParams<S>,
    render: RenderSettings,
    data: SpawnData<S>,
    capacity: usize,
    force_cpu: bool,
) -> Result<Made<S>, String> {
    if force_cpu {
        return Ok((Box::new(CpuFluid::new(data, capacity, *params, render)), None));
    }
    let reason = match RenderingServer::singleton().get_rendering_device() {
        Some(rd) => {
            let positions: Vec<S::Stored> = data.positions.iter().map(|&p| S::store(p)).collect();
            let velocities: Vec<S::Stored> = data.velocities.iter().map(|&v| S::store(v)).collect();
            let block = sim_params(params, render, capacity as u32);
            match GpuFluid::<S>::new(rd, block, &positions, &velocities) {
                Ok(gpu) => return Ok((Box::new(gpu), None)),
                Err(e) => e.to_string(),
            }
        }
        None => "there is no RenderingDevice (headless, or the Compatibility renderer)".to_owned(),
    };
    if capacity > S::CPU_FALLBACK_MAX {
        return Err(format!(
            "the GPU cannot run it ({reason}), and {capacity} particles are more than the CPU reference \
             solver runs in a frame (it takes over up to {} in {}D): lower the particle count, or set \
             force_cpu to run them on the CPU anyway",
            S::CPU_FALLBACK_MAX,
            S::DIM
        ));
    }
    Ok((Box::new(CpuFluid::new(data, capacity, *params, render)), Some(reason)))
}
