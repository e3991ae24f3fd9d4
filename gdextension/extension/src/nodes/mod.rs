//! The classes a Godot user sees; thin wiring over `sph_core` and `sim`.

mod common;
pub mod device_check;
pub mod fluid_simulation_2d;
pub mod fluid_simulation_3d;
pub mod parameters;
mod scene_colliders;
pub mod spawner;
mod surface_2d;
mod surface_3d;
mod validate;
