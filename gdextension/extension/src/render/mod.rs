//! How the fluid is drawn, over the MultiMesh whose instances the simulation writes on the GPU:
//! the speed colours, the 2D node's canvas (discs or a surface), the 3D node's particles
//! (impostors), its outline, and its screen-space surface. Nothing here simulates.

pub mod canvas_2d;
pub mod outline_3d;
pub mod particles_3d;
pub mod surface_2d;
pub mod surface_3d;
pub mod surface_views;

use godot::classes::multi_mesh::TransformFormat;
use godot::classes::{Gradient, Mesh, MultiMesh, Shader, ShaderMaterial};
use godot::obj::{Inherits, NewAlloc};
use godot::prelude::*;

use crate::sim::gpu::layout::{instance_custom_floats, GRADIENT_SAMPLES};

/// How a fluid node draws its particles.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum RenderMode {
    /// Each particle on its own (a disc, or the node's mesh), coloured by speed.
    Particles = 0,
    /// A continuous body of water built from the particles on the GPU.
    Surface = 1,
}

/// The default speed colours: blue when still, through cyan and yellow, to red.
pub fn default_gradient() -> Gd<Gradient> {
    let mut g = Gradient::new_gd();
    g.set_offsets(&PackedFloat32Array::from(&[0.0, 0.35, 0.7, 1.0][..]));
    g.set_colors(&PackedColorArray::from(
        &[
            Color::from_rgb(0.08, 0.25, 0.85),
            Color::from_rgb(0.2, 0.75, 1.0),
            Color::from_rgb(1.0, 0.9, 0.3),
            Color::from_rgb(1.0, 0.25, 0.1),
        ][..],
    ));
    g
}

/// `gradient` (or the default) sampled into the instance pass's colour table.
pub fn gradient_table(gradient: Option<&Gd<Gradient>>) -> Vec<[f32; 4]> {
    let mut gradient = gradient.cloned().unwrap_or_else(default_gradient);
    (0..GRADIENT_SAMPLES)
        .map(|i| {
            let c = gradient.sample(i as f32 / (GRADIENT_SAMPLES - 1) as f32);
            [c.r, c.g, c.b, c.a]
        })
        .collect()
}

/// A MultiMesh of `count` instances of `mesh` with colours (and in 3D custom data: the speed) in
/// `format`, its bounds given (the GPU writes the instances, so Godot cannot compute them).
pub fn particle_multimesh(format: TransformFormat, mesh: &Gd<Mesh>, count: usize, bounds: Aabb) -> Gd<MultiMesh> {
    let dim = if format == TransformFormat::TRANSFORM_3D { 3 } else { 2 };
    let mut multimesh = MultiMesh::new_gd();
    multimesh.set_transform_format(format);
    multimesh.set_use_colors(true);
    multimesh.set_use_custom_data(instance_custom_floats(dim) > 0);
    multimesh.set_mesh(mesh);
    multimesh.set_instance_count(count as i32);
    multimesh.set_custom_aabb(bounds);
    multimesh
}

/// A node for `slot`, made now when the slot is empty and returned for the fluid node to add as
/// an internal child (through its base, which Godot's notifications may re-enter); `None` once
/// made.
pub fn new_child<T: GodotClass + NewAlloc + Inherits<Node>>(slot: &mut Option<Gd<T>>) -> Option<Gd<Node>> {
    if slot.is_some() {
        return None;
    }
    let node = T::new_alloc();
    *slot = Some(node.clone());
    Some(node.upcast())
}

/// A material running the Godot shader `code`.
pub fn shader_material(code: &str) -> Gd<ShaderMaterial> {
    let mut shader = Shader::new_gd();
    shader.set_code(code);
    let mut material = ShaderMaterial::new_gd();
    material.set_shader(&shader);
    material
}
