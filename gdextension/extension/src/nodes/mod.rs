//! The classes a Godot user sees; thin wiring over `sph_core`, `sim` and `render`. The classes'
//! properties are declared once, in `sph_core`'s parameter table and in [`class_table`], and
//! generated ([`generated`]); [`core`] is what both fluid nodes share, [`state`] their saved
//! state.

mod buoyancy;
mod choices;
mod class_table;
pub(crate) mod convert;
mod core;
pub mod device_check;
mod drain;
mod emitter;
pub mod fluid_simulation_2d;
pub mod fluid_simulation_3d;
pub mod generated;
mod members;
pub mod parameters;
mod queries;
mod scene_colliders;
pub mod spawner;
pub mod state;

#[allow(unused_imports)] // The class table names them as `super::*`, like the build script.
use sph_core::params::table::{exponential, linear, Declaration, Kind, NONE};

pub use generated::{
    FluidParameters2D, FluidParameters3D, FluidSimulation2D, FluidSimulation3D, ParticleSpawner2D, ParticleSpawner3D,
};
pub use state::{FluidState2D, FluidState3D};
