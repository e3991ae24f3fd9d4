//! The 2D simulation backends the node drives: the GPU pipeline, and the CPU reference solver as
//! the fallback. Neither knows about nodes.

pub mod cpu_fluid_2d;
pub mod gpu_fluid_2d;

use godot::prelude::Rid;
use sph_core::{FluidParams, NeighbourSearch, Space2};

use crate::gpu::layout::{SimParams2D, SCAN_BLOCK};

/// Drawing settings that the instance pass needs beside the physics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Drawn radius of a particle (units).
    pub particle_size: f32,
    /// Speed mapped to the end of the colour gradient (units/s).
    pub speed_range: f32,
}

/// The parameter block of a 2D step, as the shaders read it.
pub fn sim_params_2d(p: &FluidParams<Space2>, render: RenderSettings, particle_count: u32) -> SimParams2D {
    let v2 = |v: glam::DVec2| [v.x as f32, v.y as f32];
    let grid = dense_grid(p, particle_count);
    SimParams2D {
        gravity: v2(p.gravity),
        bounds_min: v2(p.bounds_min),
        bounds_max: v2(p.bounds_max),
        interaction_point: v2(p.interaction_point),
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
        min_pressure: if p.clamp_negative_pressure { 0.0 } else { -f32::MAX },
        particle_count,
        scan_blocks: sph_core::table_size(particle_count as usize).div_ceil(SCAN_BLOCK),
        table_mask: sph_core::table_size(particle_count as usize) - 1,
        padding: 0,
        grid_min: grid.0,
        grid_size: grid.1,
    }
}

/// The dense grid over the tank for cells of `p.smoothing_radius`, with one cell of margin on
/// every side: its lower corner cell and its size, or size (0, 0) when it has more cells than
/// the hash table of `particle_count` particles (a big tank with few particles) and the cells
/// are hashed instead. A dense grid has no key collisions, and its rows of cells are contiguous
/// in the sorted order, so a neighbour walk is three runs instead of nine cells.
fn dense_grid(p: &FluidParams<Space2>, particle_count: u32) -> ([i32; 2], [u32; 2]) {
    let h = p.smoothing_radius;
    let lo = [(p.bounds_min.x / h).floor() - 1.0, (p.bounds_min.y / h).floor() - 1.0];
    let hi = [(p.bounds_max.x / h).floor() + 1.0, (p.bounds_max.y / h).floor() + 1.0];
    let size = [hi[0] - lo[0] + 1.0, hi[1] - lo[1] + 1.0];
    let table = sph_core::table_size(particle_count as usize) as f64;
    let fits = size[0] * size[1] <= table && lo.iter().chain(&hi).all(|c| c.abs() < 1.0e9);
    if !fits {
        return ([0, 0], [0, 0]);
    }
    ([lo[0] as i32, lo[1] as i32], [size[0] as u32, size[1] as u32])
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
}

/// What the node needs from a 2D simulation, whichever device runs it.
pub trait Backend2D {
    /// `"gpu"` or `"cpu"`.
    fn kind(&self) -> &'static str;
    /// Number of particles.
    fn particle_count(&self) -> usize;
    /// Takes the parameters for the next frames.
    fn set_params(&mut self, params: &FluidParams<Space2>, render: RenderSettings);
    /// Takes the speed-colour table (`GRADIENT_SAMPLES` RGBA entries).
    fn set_gradient(&mut self, colours: &[[f32; 4]]);
    /// Draws into this MultiMesh (2D transforms with colours, one instance per particle).
    fn attach_multimesh(&mut self, multimesh: Rid) -> Result<(), String>;
    /// Advances `substeps` substeps and updates the MultiMesh; an error stops the simulation.
    fn run_frame(&mut self, substeps: u32, search: NeighbourSearch) -> Result<(), String>;
    /// Positions by particle id.
    fn positions(&self) -> Vec<[f32; 2]>;
    /// Velocities by particle id.
    fn velocities(&self) -> Vec<[f32; 2]>;
    /// `[density, near density]` by particle id, as of the last step.
    fn densities(&self) -> Vec<[f32; 2]>;
    /// Milliseconds per substep in the last measured frame, if known.
    fn last_step_ms(&self) -> Option<f64>;
    /// The latest known frame statistics (on the GPU a few frames old: no stall to get them).
    fn frame_stats(&self) -> FrameStats;
    /// Particle-substeps rejected because their new state was not finite, since the start.
    fn rejected_count(&self) -> u64;
    /// Compute dispatches the last frame with substeps recorded (0 on the CPU).
    fn last_dispatches(&self) -> u32 {
        0
    }
}
