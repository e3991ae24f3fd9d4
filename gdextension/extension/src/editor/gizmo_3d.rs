//! The 3D editor's gizmos: handles on the faces of a `FluidSimulation3D`'s bounds and of each
//! spawn region (dragged along their axis, as a ReflectionProbe's), each `FluidEmitter3D`'s jet
//! as an arrow (its length the distance the jet travels in `JET_ARROW_SECONDS`, a ring of its
//! radius at the nozzle) with its rate beside the tip, and each `FluidDrain3D`'s shape as lines.
//!
//! Emitters and drains are not tool classes: in the editor they are Godot-side placeholders, so
//! their values are read through their properties, never through a Rust binding.

use glam::DVec3;
use godot::classes::mesh::ArrayType;
use godot::classes::{
    Camera3D, EditorInterface, EditorNode3DGizmo, EditorNode3DGizmoPlugin, IEditorNode3DGizmoPlugin, Material, Node3D,
    Shape3D, TextMesh,
};
use godot::prelude::*;
use sph_core::Space3;

use super::boxes;
use super::handles::{
    along_axis, drag, faces, handle_name, handle_position, handles_per_box, jet_arrow, jet_label, HandleId,
    JET_ARROW_SECONDS,
};
use crate::nodes::convert::GodotVector;
use crate::nodes::spawner::GodotRegion;

/// The materials the gizmos draw with, made by [`FluidGizmo3D::make_materials`].
const HANDLES: &str = "sph_fluid_handles";
const JET: &str = "sph_fluid_jet";
const DRAIN: &str = "sph_fluid_drain";
const RATE: &str = "sph_fluid_rate";

/// The rate label's height (m): a `Label3D`'s at its default font and pixel sizes.
const RATE_LABEL_HEIGHT: f32 = 0.16;

/// The jet's colour: its arrow and rate label.
const JET_COLOUR: Color = Color::from_rgba(0.3, 0.75, 1.0, 1.0);

/// The gizmos of the fluid's 3D nodes.
#[derive(GodotClass)]
#[class(tool, init, base = EditorNode3DGizmoPlugin)]
pub struct FluidGizmo3D {
    base: Base<EditorNode3DGizmoPlugin>,
}

impl FluidGizmo3D {
    /// A new plugin with its materials (they need the plugin to exist first).
    pub fn make() -> Gd<Self> {
        let plugin = Self::new_gd();
        let mut base = plugin.clone().upcast::<EditorNode3DGizmoPlugin>();
        base.create_handle_material(HANDLES);
        base.create_material(JET, JET_COLOUR);
        base.create_material(DRAIN, Color::from_rgba(1.0, 0.45, 0.2, 1.0));
        // Text turned to the camera and drawn over the scene, as the jet's own lines are.
        base.create_material_ex(RATE, JET_COLOUR)
            .billboard(true)
            .on_top(true)
            .done();
        plugin
    }

    /// The material `name` made in [`Self::make`].
    fn material(&self, name: &str) -> Option<Gd<Material>> {
        self.base().get_material(name).map(|m| m.upcast())
    }
}

/// The 3D classes the gizmos draw.
const CLASSES_3D: [&str; 3] = ["FluidSimulation3D", "FluidEmitter3D", "FluidDrain3D"];

/// Redraws the gizmos of the fluid's 3D nodes in `root` and below it.
pub fn update_all(root: &Gd<Node>) {
    let below = CLASSES_3D.iter().flat_map(|class| {
        root.find_children_ex("*")
            .type_(*class)
            .owned(false)
            .done()
            .iter_shared()
            .collect::<Vec<_>>()
    });
    for node in std::iter::once(root.clone()).chain(below) {
        if let Ok(mut node) = node.try_cast::<Node3D>() {
            if CLASSES_3D.iter().any(|c| node.is_class(*c)) {
                node.update_gizmos();
            }
        }
    }
}

/// The node a gizmo draws, as an object for the property access.
fn node_of(gizmo: &Option<Gd<EditorNode3DGizmo>>) -> Option<Gd<Node3D>> {
    gizmo.as_ref()?.get_node_3d()
}

#[godot_api]
impl IEditorNode3DGizmoPlugin for FluidGizmo3D {
    fn get_gizmo_name(&self) -> GString {
        "FluidSimulation3D".into()
    }

    fn has_gizmo(&self, node: Option<Gd<Node3D>>) -> bool {
        node.is_some_and(|n| {
            ["FluidSimulation3D", "FluidEmitter3D", "FluidDrain3D"]
                .iter()
                .any(|c| n.is_class(*c))
        })
    }

    fn redraw(&mut self, gizmo: Option<Gd<EditorNode3DGizmo>>) {
        let (Some(mut gizmo), Some(node)) = (gizmo.clone(), node_of(&gizmo)) else {
            return;
        };
        gizmo.clear();
        let object = node.clone().upcast::<Object>();
        if node.is_class("FluidSimulation3D") {
            let mut points = PackedVector3Array::new();
            let mut ids = PackedInt32Array::new();
            for (owner, b) in boxes::all::<Space3, Aabb>(&object).into_iter().enumerate() {
                let region = b.to_region();
                for handle in 0..handles_per_box(3) {
                    points.push(Vector3::from_core(handle_position(&region, handle)));
                    ids.push(
                        HandleId {
                            region: owner.checked_sub(1),
                            handle,
                        }
                        .encode(3),
                    );
                }
            }
            let material = self.material(HANDLES);
            gizmo.add_handles_ex(&points, material.as_ref(), &ids).done();
        } else if node.is_class("FluidEmitter3D") {
            let number = |name: &str| node.get(name).try_to::<f64>().unwrap_or(0.0);
            let length = number("speed").max(0.0) * JET_ARROW_SECONDS;
            let lines = jet_arrow::<Space3>(DVec3::ZERO, -DVec3::Z, &[DVec3::X, DVec3::Y], number("radius"), length);
            let lines = pairs(
                lines
                    .into_iter()
                    .map(|(a, b)| (Vector3::from_core(a), Vector3::from_core(b))),
            );
            let material = self.material(JET);
            gizmo.add_lines(&lines, material.as_ref());
            gizmo.add_collision_segments(&lines);
            let mut label = TextMesh::new_gd();
            label.set_text(&jet_label(
                number("rate"),
                node.get("enabled").try_to::<bool>().unwrap_or(true),
            ));
            label.set_font_size(32);
            label.set_pixel_size(RATE_LABEL_HEIGHT / 32.0);
            let beside_tip = Vector3::new(0.0, RATE_LABEL_HEIGHT, -length as f32);
            gizmo
                .add_mesh_ex(&label)
                .material(self.material(RATE).as_ref())
                .transform(Transform3D::new(Basis::IDENTITY, beside_tip))
                .done();
        } else if let Ok(shape) = node.get("shape").try_to::<Gd<Shape3D>>() {
            let Some(mesh) = shape.get_debug_mesh() else {
                return;
            };
            let lines: PackedVector3Array = (0..mesh.get_surface_count())
                .filter_map(|s| mesh.surface_get_arrays(s).get(ArrayType::VERTEX.ord() as usize))
                .filter_map(|v| v.try_to::<PackedVector3Array>().ok())
                .flat_map(|v| v.to_vec())
                .collect();
            let material = self.material(DRAIN);
            gizmo.add_lines(&lines, material.as_ref());
            gizmo.add_collision_segments(&lines);
        }
    }

    fn get_handle_name(&self, _gizmo: Option<Gd<EditorNode3DGizmo>>, handle_id: i32, _secondary: bool) -> GString {
        let Some(id) = HandleId::decode(handle_id, 3) else {
            return GString::new();
        };
        let owner = id.region.map_or("Bounds".to_owned(), |r| format!("Spawn region {r}"));
        GString::from(&format!("{owner} {}", handle_name(3, id.handle)))
    }

    fn get_handle_value(&self, gizmo: Option<Gd<EditorNode3DGizmo>>, handle_id: i32, _secondary: bool) -> Variant {
        let (Some(node), Some(id)) = (node_of(&gizmo), HandleId::decode(handle_id, 3)) else {
            return Variant::nil();
        };
        boxes::read::<Space3, Aabb>(&node.upcast(), id).map_or(Variant::nil(), |r| Aabb::from_region(r).to_variant())
    }

    fn set_handle(
        &mut self,
        gizmo: Option<Gd<EditorNode3DGizmo>>,
        handle_id: i32,
        _secondary: bool,
        camera: Option<Gd<Camera3D>>,
        screen_pos: Vector2,
    ) {
        let (Some(node), Some(id), Some(camera)) = (node_of(&gizmo), HandleId::decode(handle_id, 3), camera) else {
            return;
        };
        let object = node.clone().upcast::<Object>();
        let Some(region) = boxes::read::<Space3, Aabb>(&object, id) else {
            return;
        };
        // The pointer's ray in the node's frame, where the box's faces are axis-aligned.
        let to_local = node.get_global_transform().affine_inverse();
        let origin = (to_local * camera.project_ray_origin(screen_pos)).to_core();
        let ray = (to_local.basis * camera.project_ray_normal(screen_pos)).to_core();
        let at = handle_position(&region, id.handle);
        let mut point = at;
        for (axis, _) in faces(3, id.handle) {
            let mut unit = DVec3::ZERO;
            unit[axis] = 1.0;
            if let Some(s) = along_axis(at, unit, origin, ray) {
                point[axis] = at[axis] + s;
            }
        }
        boxes::write::<Space3, Aabb>(&object, id, drag(&region, id.handle, point));
        node.clone().update_gizmos();
    }

    fn commit_handle(
        &mut self,
        gizmo: Option<Gd<EditorNode3DGizmo>>,
        handle_id: i32,
        _secondary: bool,
        restore: Variant,
        cancel: bool,
    ) {
        let (Some(node), Some(id), Ok(before)) = (
            node_of(&gizmo),
            HandleId::decode(handle_id, 3),
            restore.try_to::<Aabb>(),
        ) else {
            return;
        };
        let object = node.clone().upcast::<Object>();
        let before = before.to_region();
        if cancel {
            boxes::write::<Space3, Aabb>(&object, id, before);
            node.clone().update_gizmos();
            return;
        }
        if let Some(mut undo) = EditorInterface::singleton().get_editor_undo_redo() {
            boxes::commit::<Space3, Aabb>(&mut undo, &object, id, before);
        }
    }
}

/// Line segments as the gizmo takes them: each pair of points one segment.
fn pairs(lines: impl Iterator<Item = (Vector3, Vector3)>) -> PackedVector3Array {
    lines.flat_map(|(a, b)| [a, b]).collect()
}
