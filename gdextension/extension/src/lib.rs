//! `sph_fluid`: the Godot 4 GDExtension of the GPU particle-fluid plugin.
//!
//! Layers: `sph_core` (physics, no Godot types) <- `gpu` (RenderingDevice plumbing, no physics
//! decisions) and `scene_tree` (following a scene tree's nodes) <- `sim` (the backends and the
//! driver) <- `render` (drawing over the simulation's MultiMesh) <- `nodes` (the classes a user
//! sees) <- `editor` (handles and previews in the editor).

use godot::prelude::*;

pub mod editor;
pub mod gpu;
pub mod nodes;
pub mod render;
pub mod scene_tree;
pub mod sim;

struct SphFluidExtension;

#[gdextension]
unsafe impl ExtensionLibrary for SphFluidExtension {}
