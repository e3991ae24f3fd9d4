//! SPH fluid physics without engine types: the reference the GPU plugin follows.
//!
//! Pipeline of one substep ([`CpuSolver::step`]):
//! 1. predict: gravity and pointer interaction change the velocities, and the
//!    positions are predicted one step ahead;
//! 2. the spatial hash ([`hash`]) is built on the predicted positions;
//! 3. density and near density are summed with the spiky kernels ([`kernels`]);
//! 4. pressure, near pressure and viscosity update the velocities;
//! 5. positions are integrated against the colliders ([`collider`]) and clamped to the
//!    bounds.
//!
//! Everything is generic over the dimension ([`Space2`], [`Space3`]); particles
//! come from a [`SpawnSpec`] and parameters from [`FluidParams`].

#![warn(missing_docs)]

pub mod collider;
pub mod emitter;
pub mod field;
pub mod hash;
pub mod kernels;
pub mod lifetime;
pub mod params;
pub mod placement;
pub mod population;
pub mod solver;
pub mod space;
pub mod spawn;
pub mod timestep;

pub use collider::{
    push_share, rigid_motion, BodySum, Collider, ColliderScale, Rotation, Shape, MAX_COLLIDERS, MAX_COLLIDER_VERTICES,
    MAX_PUSH_GRAVITIES, NO_BODY,
};
pub use emitter::{Emitted, Flow, Hold, Jet, Nozzle};
pub use field::{FieldGrid, FieldSums, FluidField, Submersion};
pub use hash::{
    table_size, NeighbourLists, NeighbourSearch, Neighbours, SpatialHash, EMPTY, HASH_PRIMES, MAX_BRUTE_FORCE_PARTICLES,
};
pub use kernels::{
    ball_fraction, ball_fraction_table, wall_fraction, wall_fraction_table, Kernels, BALL_CURVATURES, WALL_SAMPLES,
};
pub use lifetime::Lifetimes;
pub use params::{FluidParams, Issue, IssueKind, Solver};
pub use population::{Population, PopulationCounts};
pub use solver::{CpuSolver, ParticleState};
pub use space::{Space, Space2, Space3};
pub use spawn::{Amount, Region, SpawnData, SpawnSpec, SpawnerParams, MAX_SPAWN_COUNT};
pub use timestep::{plan_substeps, SubstepPlan};
