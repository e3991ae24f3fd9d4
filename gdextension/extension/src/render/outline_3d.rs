//! The 3D node's outline: the tank's edges, and in the editor the spawn regions' edges and the
//! particles to come (as points, while they stay few), as an internal MeshInstance3D rebuilt
//! only when what it shows changed.

use godot::classes::base_material_3d::{Flags, ShadingMode, Transparency};
use godot::classes::mesh::PrimitiveType;
use godot::classes::{ImmediateMesh, MeshInstance3D, StandardMaterial3D};
use godot::prelude::*;
use sph_core::{Space3, SpawnSpec};

/// The editor previews the spawned particles only up to this many (past it, only the regions).
pub const PREVIEW_MAX_PARTICLES: u64 = 20_000;

/// What an outline shows.
#[derive(Clone, Debug, PartialEq)]
pub struct OutlineSpec {
    /// The tank (m, local).
    pub bounds: Aabb,
    /// Where the particles start.
    pub spawn: SpawnSpec<Space3>,
    /// Whether to draw at all (`show_bounds`).
    pub shown: bool,
    /// In the editor: the spawn regions and points too.
    pub editor: bool,
}

/// The outline and what it was last drawn from.
#[derive(Default)]
pub struct Outline3D {
    instance: Option<Gd<MeshInstance3D>>,
    drawn: Option<OutlineSpec>,
}

impl Outline3D {
    /// The node that draws the outline when it is still to be added (as an internal child of
    /// the fluid node); made once.
    pub fn new_child(&mut self) -> Option<Gd<Node>> {
        super::new_child(&mut self.instance)
    }

    /// Redraws the outline when `spec` changed (once [`Self::new_child`] made it).
    pub fn update(&mut self, spec: OutlineSpec) {
        let Some(instance) = &mut self.instance else {
            return;
        };
        if self.drawn.as_ref() == Some(&spec) {
            return;
        }
        let mut mesh = ImmediateMesh::new_gd();
        if spec.shown {
            let material = line_material();
            mesh.surface_begin_ex(PrimitiveType::LINES).material(&material).done();
            mesh.surface_set_color(Color::from_rgba(0.8, 0.85, 0.9, 0.9));
            add_box_edges(&mut mesh, spec.bounds);
            if spec.editor {
                mesh.surface_set_color(Color::from_rgba(0.2, 0.5, 1.0, 0.8));
                for region in &spec.spawn.regions {
                    let min = Vector3::new(region.min.x as f32, region.min.y as f32, region.min.z as f32);
                    let max = Vector3::new(region.max.x as f32, region.max.y as f32, region.max.z as f32);
                    add_box_edges(&mut mesh, Aabb::new(min, max - min));
                }
            }
            mesh.surface_end();
            // The count is known before anything is spawned (a tiny spacing over a big box asks
            // for billions).
            let count = spec.spawn.count();
            if spec.editor && count > 0 && count <= PREVIEW_MAX_PARTICLES {
                mesh.surface_begin_ex(PrimitiveType::POINTS).material(&material).done();
                mesh.surface_set_color(Color::from_rgba(0.3, 0.6, 1.0, 0.8));
                for p in spec.spawn.spawn().positions {
                    mesh.surface_add_vertex(Vector3::new(p.x as f32, p.y as f32, p.z as f32));
                }
                mesh.surface_end();
            }
        }
        instance.set_mesh(&mesh);
        self.drawn = Some(spec);
    }
}

/// The twelve edges of `b` as line segments.
fn add_box_edges(mesh: &mut Gd<ImmediateMesh>, b: Aabb) {
    let corner = |i: usize| {
        let pick = |bit: usize, lo: f32, hi: f32| if i & bit != 0 { hi } else { lo };
        let (lo, hi) = (b.position, b.end());
        Vector3::new(pick(1, lo.x, hi.x), pick(2, lo.y, hi.y), pick(4, lo.z, hi.z))
    };
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                mesh.surface_add_vertex(corner(i));
                mesh.surface_add_vertex(corner(i | bit));
            }
        }
    }
}

/// Unshaded lines and points in their vertex colour.
fn line_material() -> Gd<StandardMaterial3D> {
    let mut material = StandardMaterial3D::new_gd();
    material.set_shading_mode(ShadingMode::UNSHADED);
    material.set_flag(Flags::ALBEDO_FROM_VERTEX_COLOR, true);
    material.set_transparency(Transparency::ALPHA);
    material
}
