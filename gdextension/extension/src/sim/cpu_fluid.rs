//! The fallback backend: the f64 reference solver of `sph_core` on the CPU, in 2D or 3D, drawn
//! through the same MultiMesh (one upload per frame, since the state lives in main memory).

use std::time::Instant;

use godot::classes::RenderingServer;
use godot::prelude::*;
use sph_core::{BodySum, Collider, CpuSolver, FluidParams, NeighbourSearch, SpawnData};

use super::{Backend, Dimension, FrameStats, RenderSettings};
use crate::sim::gpu::layout::{instance_floats, GRADIENT_SAMPLES};

/// The fluid of dimension `S` on the CPU.
pub struct CpuFluid<S: Dimension> {
    solver: CpuSolver<S>,
    params: FluidParams<S>,
    render: RenderSettings,
    gradient: Vec<[f32; 4]>,
    multimesh: Option<Rid>,
    last_step_ms: Option<f64>,
    stats: FrameStats,
}

impl<S: Dimension> CpuFluid<S> {
    /// A CPU simulation of `spawn`.
    pub fn new(spawn: SpawnData<S>, params: FluidParams<S>, render: RenderSettings) -> Self {
        CpuFluid {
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

    /// The instances in the layout the GPU's instance pass writes: per particle a DIM x 4
    /// row-major transform (a uniform scale and the position), then RGBA.
    fn write_instances(&self, multimesh: Rid) {
        let size = self.render.particle_size;
        let floats = instance_floats(S::DIM) as usize;
        let mut data = Vec::with_capacity(self.solver.len() * floats);
        for (x, v) in self.solver.positions().iter().zip(self.solver.velocities()) {
            for row in 0..S::DIM {
                for column in 0..3 {
                    data.push(if row == column { size } else { 0.0 });
                }
                data.push(x[row] as f32);
            }
            data.extend_from_slice(&self.colour(S::dot(*v, *v).sqrt()));
        }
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
}
