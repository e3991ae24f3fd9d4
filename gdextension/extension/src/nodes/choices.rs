//! The enums of the inspector: the solver and the neighbour search.

use godot::prelude::*;
use sph_core::{NeighbourSearch, Solver};

/// Which step advances the fluid.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum FluidSolver {
    /// Force-based SPH: pressure and near pressure from an equation of state.
    /// Accurate; stiff water needs many small substeps (the water preset runs 20 per frame).
    Forces = 0,
    /// Position Based Fluids (Macklin & Müller 2013) on the Forces solver's density kernel: a few
    /// constraint iterations per step keep the density near rest, stable at one or two steps
    /// per 60 Hz frame (the realtime preset). Ignores the pressure multipliers.
    PositionBased = 1,
}

impl From<FluidSolver> for Solver {
    fn from(s: FluidSolver) -> Self {
        match s {
            FluidSolver::Forces => Solver::Forces,
            FluidSolver::PositionBased => Solver::PositionBased,
        }
    }
}

impl From<Solver> for FluidSolver {
    fn from(s: Solver) -> Self {
        match s {
            Solver::Forces => FluidSolver::Forces,
            Solver::PositionBased => FluidSolver::PositionBased,
        }
    }
}

/// How the simulation finds each particle's neighbours.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum NeighbourSearchMode {
    /// Spatial hash on the GPU: O(N) per step. The normal choice.
    Hash = 0,
    /// Every pair, O(N^2): the report's method, kept as the benchmark baseline and test oracle.
    BruteForce = 1,
}

impl From<NeighbourSearchMode> for NeighbourSearch {
    fn from(m: NeighbourSearchMode) -> Self {
        match m {
            NeighbourSearchMode::Hash => NeighbourSearch::Hash,
            NeighbourSearchMode::BruteForce => NeighbourSearch::BruteForce,
        }
    }
}
