//! The fallback backend: the f64 reference solver of `sph_core` on the CPU, drawn through the
//! same MultiMesh (one upload per frame, since the state lives in main memory).

use std::time::Instant;

use godot::classes::RenderingServer;
use godot::prelude::*;
use sph_core::{CpuSolver, FluidParams, NeighbourSearch, Space2, SpawnData};

use super::{Backend2D, FrameStats, RenderSettings};
use crate::gpu::layout::{GRADIENT_SAMPLES, INSTANCE_FLOATS_2D};

/// The 2D fluid on the CPU.
pub struct CpuFluid2D {
    solver: CpuSolver<Space2>,
    params: FluidParams<Space2>,
    render: RenderSettings,
    gradient: Vec<[f32; 4]>,
    multimesh: Option<Rid>,
    last_step_ms: Option<f64>,
    stats: FrameStats,
}

impl CpuFluid2D {
    /// A CPU simulation of `spawn`.
    pub fn new(spawn: SpawnData<Space2>, params: FluidParams<Space2>, render: RenderSettings) -> Self {
        CpuFluid2D {
            solver: CpuSolver::new(spawn),
            params,
            render,
            gradient: vec![[1.0; 4]; GRADIENT_SAMPLES as usize],
            multimesh: None,
            last_step_ms: None,
            stats: FrameStats::default(),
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

    fn write_instances(&self, multimesh: Rid) {
        let size = self.render.particle_size;
        let mut data = Vec::with_capacity(self.solver.len() * INSTANCE_FLOATS_2D as usize);
        for (x, v) in self.solver.positions().iter().zip(self.solver.velocities()) {
            let c = self.colour(v.length());
            data.extend_from_slice(&[
                size, 0.0, 0.0, x.x as f32, 0.0, size, 0.0, x.y as f32, c[0], c[1], c[2], c[3],
            ]);
        }
        RenderingServer::singleton().multimesh_set_buffer(multimesh, &PackedFloat32Array::from(data.as_slice()));
    }
}

fn to_f32(v: &[glam::DVec2]) -> Vec<[f32; 2]> {
    v.iter().map(|p| [p.x as f32, p.y as f32]).collect()
}

impl Backend2D for CpuFluid2D {
    fn kind(&self) -> &'static str {
        "cpu"
    }
    fn particle_count(&self) -> usize {
        self.solver.len()
    }
    fn set_params(&mut self, params: &FluidParams<Space2>, render: RenderSettings) {
        self.params = *params;
        self.render = render;
    }
    fn set_gradient(&mut self, colours: &[[f32; 4]]) {
        self.gradient = colours.to_vec();
    }
    fn attach_multimesh(&mut self, multimesh: Rid) -> Result<(), String> {
        self.multimesh = Some(multimesh);
        Ok(())
    }
    fn run_frame(&mut self, substeps: u32, search: NeighbourSearch) -> Result<(), String> {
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
            }
            self.last_step_ms = Some(start.elapsed().as_secs_f64() * 1000.0 / substeps as f64);
            self.stats = stats;
        }
        if let Some(multimesh) = self.multimesh {
            self.write_instances(multimesh);
        }
        Ok(())
    }
    fn positions(&self) -> Vec<[f32; 2]> {
        to_f32(self.solver.positions())
    }
    fn velocities(&self) -> Vec<[f32; 2]> {
        to_f32(self.solver.velocities())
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
}
