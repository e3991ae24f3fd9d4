//! The 3D node's particles: an internal MultiMeshInstance3D over the MultiMesh the simulation
//! writes, drawn with the node's mesh or as sphere impostors, which follows the node's transform
//! and visibility.

use godot::classes::geometry_instance_3d::ShadowCastingSetting;
use godot::classes::multi_mesh::TransformFormat;
use godot::classes::{Material, Mesh, MultiMesh, MultiMeshInstance3D, QuadMesh};
use godot::prelude::*;

use super::particle_multimesh;
use crate::sim::driver::Canvas;
use crate::sim::RenderSettings;

/// The 3D node's particle drawing.
#[derive(Default)]
pub struct Particles3D {
    instance: Option<Gd<MultiMeshInstance3D>>,
    sphere: Option<Gd<Mesh>>,
}

/// [`Particles3D`] set up with a mesh and bounds: the driver's [`Canvas`].
pub struct ParticleCanvas {
    instance: Gd<MultiMeshInstance3D>,
    mesh: Gd<Mesh>,
    bounds: Aabb,
}

impl Canvas for ParticleCanvas {
    fn show(&mut self, count: usize, render: &RenderSettings) -> Rid {
        let bounds = self.bounds.grow(render.particle_size.max(0.01));
        let multimesh = particle_multimesh(TransformFormat::TRANSFORM_3D, &self.mesh, count, bounds);
        let rid = multimesh.get_rid();
        self.instance.set_multimesh(&multimesh);
        rid
    }

    fn hide(&mut self) {
        self.instance.set_multimesh(Gd::null_arg());
    }
}

impl Particles3D {
    /// The node that draws the particles when it is still to be added (as an internal child of
    /// the fluid node); made once.
    pub fn new_child(&mut self) -> Option<Gd<Node>> {
        super::new_child(&mut self.instance)
    }

    /// The node that draws the particles ([`Self::new_child`] made it).
    pub fn instance(&self) -> Gd<MultiMeshInstance3D> {
        self.instance
            .clone()
            .expect("the fluid node adds its particles' child first")
    }

    /// The canvas that draws each particle as `mesh` (impostors when `None`) inside `bounds`.
    pub fn canvas(&mut self, mesh: Option<Gd<Mesh>>, bounds: Aabb) -> ParticleCanvas {
        let mesh = mesh.unwrap_or_else(|| self.sphere.get_or_insert_with(unit_sphere).clone());
        ParticleCanvas {
            instance: self.instance(),
            mesh,
            bounds,
        }
    }

    /// The MultiMesh being drawn, if any.
    pub fn multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.instance.as_ref().and_then(|i| i.get_multimesh())
    }

    /// Applies the node's material override and shadow setting, and shows the particles or
    /// hides them (while a surface draws them).
    pub fn restyle(&mut self, material: Option<Gd<Material>>, cast_shadows: bool, visible: bool) {
        let Some(instance) = &mut self.instance else {
            return;
        };
        let shadows = if cast_shadows {
            ShadowCastingSetting::ON
        } else {
            ShadowCastingSetting::OFF
        };
        if instance.get_material_override() != material {
            instance.set_material_override(material.as_ref());
        }
        if instance.get_cast_shadows_setting() != shadows {
            instance.set_cast_shadows_setting(shadows);
        }
        if instance.is_visible() != visible {
            instance.set_visible(visible);
        }
    }
}

/// Turns the quad to the camera (in the shadow pass to the light, so shadows are discs too) at
/// the instance's scale, and shades the unit disc on it as a lit sphere in the instance's speed
/// colour: two triangles a particle where a sphere mesh takes dozens.
const IMPOSTOR_SHADER: &str = "shader_type spatial;

void vertex() {
    float scale = length(MODEL_MATRIX[0].xyz);
    MODELVIEW_MATRIX = VIEW_MATRIX * mat4(INV_VIEW_MATRIX[0] * scale, INV_VIEW_MATRIX[1] * scale,
        INV_VIEW_MATRIX[2] * scale, MODEL_MATRIX[3]);
    MODELVIEW_NORMAL_MATRIX = mat3(MODELVIEW_MATRIX);
}

void fragment() {
    vec2 d = UV * 2.0 - 1.0;
    float r2 = dot(d, d);
    if (r2 > 1.0) {
        discard;
    }
    NORMAL = normalize(vec3(d.x, -d.y, sqrt(1.0 - r2)));
    ALBEDO = COLOR.rgb;
    ROUGHNESS = 0.25;
}
";

/// A 2 x 2 quad (unit radius, scaled by `particle_size` per instance) drawn as a sphere impostor.
fn unit_sphere() -> Gd<Mesh> {
    let material = super::shader_material(IMPOSTOR_SHADER);
    let mut quad = QuadMesh::new_gd();
    quad.set_size(Vector2::new(2.0, 2.0));
    quad.set_material(&material);
    quad.upcast()
}
