//! The 2D node's drawing on its canvas item: each particle as a disc (or the node's mesh), or in
//! SURFACE mode one body of water ([`super::surface_2d`]), over the MultiMesh the simulation
//! writes. The layer is a child canvas item of the node's own, so it follows the node's
//! transform, visibility, modulate and z-index, with a material of its own (the disc cut) that
//! leaves the node's `material` property to the user.

use godot::classes::mesh::PrimitiveType;
use godot::classes::multi_mesh::TransformFormat;
use godot::classes::rendering_server::ArrayType;
use godot::classes::{ArrayMesh, Mesh, MultiMesh, RenderingServer, ShaderMaterial};
use godot::prelude::*;

use super::particle_multimesh;
use super::surface_2d::{FieldLayout, SurfaceLayer, SurfaceMaterials};
use crate::sim::driver::Canvas;
use crate::sim::RenderSettings;

/// What the 2D node draws with, from its validated settings.
pub struct Style2D {
    /// The node's canvas item.
    pub parent: Rid,
    /// The node's viewport, which renders SURFACE's field first.
    pub viewport: Rid,
    /// The tank (px, local).
    pub bounds: Rect2,
    /// SURFACE's texels per px, or `None` in PARTICLES mode.
    pub surface_scale: Option<f32>,
    /// The particles' spacing (px), which sizes SURFACE's blobs.
    pub spacing: f32,
    /// The user's particle mesh (PARTICLES mode).
    pub mesh: Option<Gd<Mesh>>,
    /// The node has a material of its own, which the disc then uses.
    pub node_material: bool,
}

/// The canvas item that draws the particles one by one.
struct ParticleLayer {
    item: Rid,
    material: Option<Rid>,
}

impl ParticleLayer {
    fn new(parent: Rid, multimesh: &Gd<MultiMesh>, material: Option<Rid>) -> Self {
        let mut rs = RenderingServer::singleton();
        let item = rs.canvas_item_create();
        rs.canvas_item_set_parent(item, parent);
        match material {
            Some(material) => rs.canvas_item_set_material(item, material),
            None => rs.canvas_item_set_use_parent_material(item, true),
        }
        rs.canvas_item_add_multimesh(item, multimesh.get_rid());
        ParticleLayer { item, material }
    }
}

impl Drop for ParticleLayer {
    fn drop(&mut self) {
        RenderingServer::singleton().free_rid(self.item);
    }
}

/// How the particles are drawn: one of the two render modes, each freeing its RIDs on drop.
enum Layer {
    Particles(ParticleLayer),
    Surface(SurfaceLayer),
}

/// What a layer is built from: the render mode with what it needs.
enum Look {
    /// With the disc material, or none for the node's own.
    Particles(Option<Rid>),
    /// With the field's layout, the node's viewport and the node's materials.
    Surface(FieldLayout, Rid, SurfaceMaterials),
}

impl Look {
    fn build(&self, parent: Rid, multimesh: &Gd<MultiMesh>) -> Layer {
        match self {
            Look::Particles(material) => Layer::Particles(ParticleLayer::new(parent, multimesh, *material)),
            Look::Surface(layout, viewport, materials) => {
                Layer::Surface(SurfaceLayer::new(parent, *viewport, multimesh, materials, *layout))
            }
        }
    }

    /// Whether `layer` already draws this look.
    fn drawn_by(&self, layer: &Layer) -> bool {
        match (self, layer) {
            (Look::Particles(material), Layer::Particles(l)) => l.material == *material,
            (Look::Surface(layout, ..), Layer::Surface(l)) => l.layout == *layout,
            _ => false,
        }
    }
}

/// What draws a running simulation (the layer first: the canvas must forget the MultiMesh
/// before it is freed).
struct Drawing {
    layer: Layer,
    multimesh: Gd<MultiMesh>,
}

/// The 2D node's drawing, and the meshes and materials it makes once.
#[derive(Default)]
pub struct Canvas2D {
    drawing: Option<Drawing>,
    quad: Option<Gd<ArrayMesh>>,
    disc_material: Option<Gd<ShaderMaterial>>,
    surface_materials: Option<SurfaceMaterials>,
}

/// A [`Canvas2D`] set up for one style: the driver's [`Canvas`].
pub struct StyledCanvas<'a> {
    canvas: &'a mut Canvas2D,
    mesh: Gd<Mesh>,
    look: Look,
    parent: Rid,
    bounds: Rect2,
}

impl Canvas for StyledCanvas<'_> {
    fn show(&mut self, count: usize, render: &RenderSettings) -> Rid {
        let b = self.bounds.grow(render.particle_size.max(1.0));
        let bounds = Aabb::new(
            Vector3::new(b.position.x, b.position.y, -1.0),
            Vector3::new(b.size.x, b.size.y, 2.0),
        );
        let multimesh = particle_multimesh(TransformFormat::TRANSFORM_2D, &self.mesh, count, bounds);
        let layer = self.look.build(self.parent, &multimesh);
        let rid = multimesh.get_rid();
        self.canvas.drawing = Some(Drawing { layer, multimesh });
        rid
    }

    fn hide(&mut self) {
        self.canvas.drawing = None;
    }
}

impl Canvas2D {
    /// The canvas that draws in `style`, and SURFACE's field size when its sides were capped.
    pub fn styled(&mut self, style: &Style2D) -> (StyledCanvas<'_>, Option<Vector2i>) {
        let mut capped = None;
        let look = match style.surface_scale {
            None => Look::Particles(self.particle_material(style)),
            Some(scale) => {
                let (layout, was_capped) = FieldLayout::new(style.bounds, style.spacing, scale);
                capped = was_capped.then_some(layout.texels);
                let materials = self.surface_materials.get_or_insert_with(SurfaceMaterials::default);
                Look::Surface(layout, style.viewport, materials.clone())
            }
        };
        let mesh = self.particle_mesh(style);
        let canvas = StyledCanvas {
            canvas: self,
            mesh,
            look,
            parent: style.parent,
            bounds: style.bounds,
        };
        (canvas, capped)
    }

    /// Rebuilds the drawing's layer when the render mode, the field's layout or the particles'
    /// material changed; the MultiMesh, which the simulation writes, stays. A hidden node's
    /// surface field is not rendered. Returns SURFACE's field size when its sides were capped.
    pub fn restyle(&mut self, style: &Style2D, visible: bool) -> Option<Vector2i> {
        self.drawing.as_ref()?;
        let (target, capped) = self.styled(style);
        let StyledCanvas {
            canvas,
            mesh,
            look,
            parent,
            ..
        } = target;
        let drawing = canvas.drawing.as_mut().expect("checked above");
        if !look.drawn_by(&drawing.layer) {
            drawing.multimesh.set_mesh(&mesh);
            drawing.layer = look.build(parent, &drawing.multimesh);
        }
        if let Layer::Surface(surface) = &mut drawing.layer {
            surface.set_active(visible);
        }
        capped
    }

    /// The MultiMesh of the running simulation.
    pub fn multimesh(&self) -> Option<Gd<MultiMesh>> {
        self.drawing.as_ref().map(|d| d.multimesh.clone())
    }

    /// The mesh of one particle: the user's, or the quad (always in SURFACE mode, whose blobs
    /// are drawn on it).
    fn particle_mesh(&mut self, style: &Style2D) -> Gd<Mesh> {
        if let (Some(mesh), None) = (&style.mesh, style.surface_scale) {
            return mesh.clone();
        }
        self.quad.get_or_insert_with(unit_quad).clone().upcast()
    }

    /// The disc material for the default quad, or none (the node's material applies) for a
    /// mesh of the user's or when the node has a material.
    fn particle_material(&mut self, style: &Style2D) -> Option<Rid> {
        if style.mesh.is_some() || style.node_material {
            return None;
        }
        Some(self.disc_material.get_or_insert_with(disc_material).get_rid())
    }
}

/// A square from -1 to 1 (two triangles) with UVs from 0 to 1: the disc material cuts the unit
/// disc out of it, six vertices a particle instead of a polygon's dozens.
fn unit_quad() -> Gd<ArrayMesh> {
    let corners = [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
    ];
    let vertices: PackedVector2Array = corners.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
    let uvs: PackedVector2Array = corners
        .iter()
        .map(|&(x, y)| Vector2::new((x + 1.0) * 0.5, (y + 1.0) * 0.5))
        .collect();
    let mut arrays = VarArray::new();
    arrays.resize(ArrayType::MAX.ord() as usize, &Variant::nil());
    arrays.set(ArrayType::VERTEX.ord() as usize, &vertices.to_variant());
    arrays.set(ArrayType::TEX_UV.ord() as usize, &uvs.to_variant());
    let mut mesh = ArrayMesh::new_gd();
    mesh.add_surface_from_arrays(PrimitiveType::TRIANGLES, &arrays);
    mesh
}

/// Cuts the unit disc out of the quad, with an edge about a pixel wide for anti-aliasing; the
/// colour is the instance's (speed) colour.
const DISC_SHADER: &str = "shader_type canvas_item;

void fragment() {
    float r = length(UV * 2.0 - 1.0);
    float edge = max(fwidth(r), 1e-4);
    float coverage = clamp((1.0 - r) / edge + 0.5, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    COLOR.a *= coverage;
}
";

fn disc_material() -> Gd<ShaderMaterial> {
    super::shader_material(DISC_SHADER)
}
