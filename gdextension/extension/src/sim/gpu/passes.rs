//! The passes of the step and how each variant of it is compiled: the ones every variant shares,
//! and the solver's, which depend on the features a frame needs.

use godot::classes::RenderingDevice;
use godot::prelude::*;
use sph_core::{NeighbourSearch, Solver};

use super::buffers::Buffers;
use super::layout::SimParams;
use super::GpuError;
use crate::gpu::device::{ComputeList, ComputePipeline, UniformSet};
use crate::gpu::source::{ExpandedSource, ShaderError};

/// Environment variable naming a pass (e.g. `10_predict`) to make fail to compile: tests use it
/// to prove the CPU fallback.
pub const SHADER_FAULT_VARIABLE: &str = "SPH_FLUID_INJECT_SHADER_FAULT";

/// A pass with its uniform set (the set first, so that it drops before its pipeline).
pub(super) struct Pass {
    set: UniformSet,
    pipeline: ComputePipeline,
}

impl Pass {
    fn new(rd: &Gd<RenderingDevice>, file: &str, dim: usize, bindings: &[(u32, Rid)]) -> Result<Self, GpuError> {
        let pipeline = compile_pass(rd, file, dimension_define(dim)).map_err(GpuError::Shader)?;
        let set = pipeline.uniform_set(bindings).map_err(GpuError::Device)?;
        Ok(Pass { set, pipeline })
    }

    pub(super) fn dispatch(&self, list: &mut ComputeList, groups: u32) {
        list.dispatch(&self.pipeline, &self.set, groups, None);
    }

    /// Records the pass with `push` as its push constant.
    pub(super) fn dispatch_with(&self, list: &mut ComputeList, groups: u32, push: &[u8]) {
        list.dispatch(&self.pipeline, &self.set, groups, Some(push));
    }
}

/// The passes every variant shares: removal and appending before a frame's steps, prediction
/// with the counting sort's count, and the rest of the hash's counting sort.
pub(super) struct CommonPasses {
    pub(super) remove: Pass,
    pub(super) append: Pass,
    pub(super) predict: Pass,
    pub(super) scan_blocks: Pass,
    pub(super) scan_totals: Pass,
    pub(super) scatter: Pass,
    pub(super) reorder: Pass,
}

impl CommonPasses {
    pub(super) fn new(rd: &Gd<RenderingDevice>, dim: usize, buffers: &Buffers) -> Result<Self, GpuError> {
        let all = buffers.bindings(false);
        let pass = |file: &str| Pass::new(rd, file, dim, &all);
        Ok(CommonPasses {
            remove: pass("05_remove")?,
            append: pass("07_append")?,
            predict: pass("10_predict")?,
            scan_blocks: pass("30_scan_blocks")?,
            scan_totals: pass("32_scan_totals")?,
            scatter: pass("40_scatter")?,
            reorder: pass("60_reorder")?,
        })
    }
}

/// The define that compiles a pass for `dim` dimensions.
pub(super) fn dimension_define(dim: usize) -> Vec<(&'static str, String)> {
    vec![("DIM", dim.to_string())]
}

/// Compiles `shaders/fluid/<file>.glsl` with `defines`.
pub(super) fn compile_pass(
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

/// The most colliders every thread visits without its workgroup's cull: with these few, the
/// per-thread bounding-sphere checks cost less than the cull, whose barriers alone made the 16k
/// realtime dam break on a tile floor about 1.4 times as slow per step on lavapipe.
pub const UNCULLED_COLLIDERS: u32 = 32;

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
    /// More colliders than [`UNCULLED_COLLIDERS`]: each workgroup first finds those near it.
    pub collider_culling: bool,
    /// Position-based solver with a `max_density_error`: the iterations stop on the device.
    pub error_control: bool,
    /// Colliders of level geometry, sampled from distance grids.
    pub distance_grids: bool,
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
            collider_culling: params.collider_count > UNCULLED_COLLIDERS,
            error_control: solver == Solver::PositionBased && params.max_density_error > 0.0,
            distance_grids: params.grid_count > 0,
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
            ("COLLIDER_CULLING", flag(self.collider_culling)),
            ("ERROR_CONTROL", flag(self.error_control)),
        ]);
        // Defined only where on: the passes outside the variants (removal) never see a grid.
        if self.distance_grids {
            defines.push(("DISTANCE_GRIDS", "1".to_owned()));
        }
        defines
    }
}

/// A pass of one variant with its uniform set, or its two sets where it reads the
/// position-based iterate (one per side of the ping-pong). The sets come first so that they
/// drop before the pipeline they were made for.
pub(super) struct VariantPass {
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
    pub(super) fn dispatch(&self, list: &mut ComputeList, side: usize, groups: u32) {
        list.dispatch(&self.pipeline, &self.sets[side.min(self.sets.len() - 1)], groups, None);
    }
}

/// The solver passes of one variant, those that depend on the features.
// A handful of these live in a map for the simulation's life: their size does not matter.
#[allow(clippy::large_enum_variant)]
pub(super) enum SolverPasses {
    /// Density, forces (the seed's eqs. 1-8), then the move.
    Forces {
        density: VariantPass,
        forces: VariantPass,
        integrate: VariantPass,
    },
    /// Per iteration the constraint (the first one walks the cells and writes the neighbour
    /// lists, the others walk the lists), with a `max_density_error` the stop's decision (the
    /// first iteration's, then the others'), then the correction (ping-pong; the last one also
    /// writes the velocities); then the integrate pass with viscosity.
    PositionBased {
        first_constraint: VariantPass,
        constraint: VariantPass,
        decide: Option<[VariantPass; 2]>,
        correct: VariantPass,
        last_correct: VariantPass,
        integrate: VariantPass,
    },
}

impl SolverPasses {
    pub(super) fn new(rd: &Gd<RenderingDevice>, features: Features, buffers: &Buffers) -> Result<Self, GpuError> {
        let plain = [buffers.solver_bindings(false)];
        let sides = [buffers.solver_bindings(false), buffers.solver_bindings(true)];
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
                decide: if features.error_control {
                    Some([
                        VariantPass::new(rd, "76_pbf_converged", with("FIRST_ITERATION"), &plain)?,
                        pass("76_pbf_converged", &plain)?,
                    ])
                } else {
                    None
                },
                last_correct: VariantPass::new(rd, "74_pbf_correct", with("LAST_ITERATION"), &sides)?,
                integrate: pass("94_pbf_integrate", &sides)?,
            },
        })
    }
}
