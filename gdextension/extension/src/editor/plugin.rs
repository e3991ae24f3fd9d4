//! `FluidEditorPlugin`: the editor plugin godot-rust registers by itself (no project setting to
//! enable). It adds the 3D gizmos ([`super::gizmo_3d`]) and forwards the 2D canvas's drawing and
//! input for the selected fluid node, emitter or drain to [`super::canvas_2d`].

use godot::classes::{Control, EditorInterface, EditorPlugin, IEditorPlugin, InputEvent, Node2D};
use godot::prelude::*;

use super::canvas_2d::{self, Drag};
use super::gizmo_3d::{self, FluidGizmo3D};

/// The 2D classes whose selection the plugin draws over.
const CLASSES_2D: [&str; 3] = ["FluidSimulation2D", "FluidEmitter2D", "FluidDrain2D"];

#[derive(GodotClass)]
#[class(tool, init, base = EditorPlugin)]
pub struct FluidEditorPlugin {
    gizmo: Option<Gd<FluidGizmo3D>>,
    edited: Option<Gd<Node2D>>,
    dragging: Option<Drag>,
    base: Base<EditorPlugin>,
}

#[godot_api]
impl FluidEditorPlugin {
    /// Redraws the handles after a value changed: the 2D overlay and the 3D gizmos of the
    /// edited scene's fluid nodes (their setters do not ask for it).
    #[func]
    fn refresh(&mut self) {
        self.base_mut().update_overlays();
        if let Some(root) = EditorInterface::singleton().get_edited_scene_root() {
            gizmo_3d::update_all(&root);
        }
    }

    /// The selected 2D node, while it still exists.
    fn edited(&self) -> Option<Gd<Node2D>> {
        self.edited.clone().filter(|n| n.is_instance_valid())
    }
}

#[godot_api]
impl IEditorPlugin for FluidEditorPlugin {
    fn enter_tree(&mut self) {
        let gizmo = FluidGizmo3D::make();
        self.base_mut().add_node_3d_gizmo_plugin(&gizmo);
        self.gizmo = Some(gizmo);
        // An undo, a redo or an inspector edit changes what the handles show.
        let refresh = self.to_gd().callable("refresh");
        if let Some(mut undo) = self.base().get_undo_redo() {
            undo.connect("version_changed", &refresh);
        }
    }

    fn exit_tree(&mut self) {
        let refresh = self.to_gd().callable("refresh");
        if let Some(mut undo) = self.base().get_undo_redo() {
            undo.disconnect("version_changed", &refresh);
        }
        if let Some(gizmo) = self.gizmo.take() {
            self.base_mut().remove_node_3d_gizmo_plugin(&gizmo);
        }
    }

    fn handles(&self, object: Gd<Object>) -> bool {
        CLASSES_2D.iter().any(|c| object.is_class(*c))
    }

    fn edit(&mut self, object: Option<Gd<Object>>) {
        self.edited = object.and_then(|o| o.try_cast::<Node2D>().ok());
        self.dragging = None;
        self.base_mut().update_overlays();
    }

    fn make_visible(&mut self, visible: bool) {
        if !visible {
            self.edited = None;
            self.dragging = None;
        }
        self.base_mut().update_overlays();
    }

    fn forward_canvas_draw_over_viewport(&mut self, overlay: Option<Gd<Control>>) {
        if let (Some(mut overlay), Some(node)) = (overlay, self.edited()) {
            canvas_2d::draw(&mut overlay, &node);
        }
    }

    fn forward_canvas_gui_input(&mut self, event: Option<Gd<InputEvent>>) -> bool {
        let (Some(event), Some(node), Some(mut undo)) = (event, self.edited(), self.base().get_undo_redo()) else {
            return false;
        };
        let used = canvas_2d::input(&event, &node, &mut self.dragging, &mut undo);
        if used {
            self.base_mut().update_overlays();
        }
        used
    }
}
