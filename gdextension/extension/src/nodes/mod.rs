//! The classes a Godot user sees; thin wiring over `sph_core` and `gpu`.

pub mod device_check;
