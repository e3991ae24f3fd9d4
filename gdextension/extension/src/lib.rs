//! `sph_fluid`: the Godot 4 GDExtension of the GPU particle-fluid plugin.
//!
//! Layers: `sph_core` (physics, no Godot types) <- `gpu` (RenderingDevice plumbing, no physics
//! decisions) <- `nodes` (the classes a user sees).

use godot::prelude::*;

pub mod gpu;
pub mod nodes;
pub mod sim;

struct SphFluidExtension;

#[gdextension]
unsafe impl ExtensionLibrary for SphFluidExtension {}
