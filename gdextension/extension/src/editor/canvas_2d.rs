//! The 2D editor's overlay over the canvas: handles on the edges and corners of a selected
//! `FluidSimulation2D`'s bounds and spawn regions (dragged with the mouse, as a rectangle
//! collision shape's), and the jet arrows of its emitters and the shapes of its drains (or of
//! the selected emitter or drain). A drag is one undoable action; Escape or the right button
//! cancels it.
//!
//! Emitters and drains are not tool classes: in the editor they are Godot-side placeholders, so
//! their values are read through their properties.

use glam::DVec2;
use godot::classes::{
    Control, EditorUndoRedoManager, InputEvent, InputEventKey, InputEventMouseButton, InputEventMouseMotion, Node2D,
    Shape2D,
};
use godot::global::{Key, MouseButton};
use godot::prelude::*;
use sph_core::{Region, Space2};

use super::boxes;
use super::handles::{drag, handle_position, handles_per_box, jet_arrow, jet_label, HandleId, JET_ARROW_SECONDS};
use crate::nodes::convert::GodotVector;
use crate::nodes::spawner::GodotRegion;

/// How near the pointer must be to a handle to grab it (screen px).
const GRAB_RADIUS: f32 = 8.0;
/// Half a handle's square (screen px).
const HANDLE_HALF: f32 = 4.0;

const BOUNDS_COLOUR: Color = Color::from_rgba(0.8, 0.85, 0.9, 1.0);
const REGION_COLOUR: Color = Color::from_rgba(0.3, 0.6, 1.0, 1.0);
const JET_COLOUR: Color = Color::from_rgba(0.3, 0.75, 1.0, 1.0);
const DRAIN_COLOUR: Color = Color::from_rgba(1.0, 0.45, 0.2, 0.6);

/// A drag in progress: the handle and its box when the drag began.
pub struct Drag {
    id: HandleId,
    before: Region<Space2>,
}

/// The node's frame to the overlay's: the editor's view of the canvas is the viewport's global
/// canvas transform, which `get_global_transform_with_canvas()` leaves out.
fn to_screen(node: &Gd<Node2D>) -> Transform2D {
    node.get_viewport_transform() * node.get_global_transform()
}

/// Every handle of the fluid node `node`, where it stands on the overlay.
fn handles(node: &Gd<Node2D>) -> Vec<(HandleId, Vector2)> {
    let xform = to_screen(node);
    let mut out = Vec::new();
    for (owner, b) in boxes::all::<Space2, Rect2>(&node.clone().upcast())
        .into_iter()
        .enumerate()
    {
        let region = b.to_region();
        for handle in 0..handles_per_box(2) {
            let id = HandleId {
                region: owner.checked_sub(1),
                handle,
            };
            out.push((id, xform * Vector2::from_core(handle_position(&region, handle))));
        }
    }
    out
}

/// Draws what the editor shows for `node` on `overlay`.
pub fn draw(overlay: &mut Gd<Control>, node: &Gd<Node2D>) {
    if node.is_class("FluidSimulation2D") {
        for (id, at) in handles(node) {
            let colour = if id.region.is_some() {
                REGION_COLOUR
            } else {
                BOUNDS_COLOUR
            };
            let square = Rect2::new(at - Vector2::splat(HANDLE_HALF), Vector2::splat(2.0 * HANDLE_HALF));
            overlay.draw_rect(square, colour);
            overlay
                .draw_rect_ex(square, Color::BLACK)
                .filled(false)
                .width(1.0)
                .done();
        }
        for child in members(node) {
            draw_member(overlay, &child);
        }
    } else {
        draw_member(overlay, node);
    }
}

/// The emitters and drains below the fluid node `node`.
fn members(node: &Gd<Node2D>) -> Vec<Gd<Node2D>> {
    ["FluidEmitter2D", "FluidDrain2D"]
        .iter()
        .flat_map(|class| {
            node.find_children_ex("*")
                .type_(*class)
                .owned(false)
                .done()
                .iter_shared()
                .collect::<Vec<_>>()
        })
        .filter_map(|n| n.try_cast::<Node2D>().ok())
        .collect()
}

/// Draws an emitter's jet arrow and rate, or a drain's shape.
fn draw_member(overlay: &mut Gd<Control>, node: &Gd<Node2D>) {
    let xform = to_screen(node);
    if node.is_class("FluidEmitter2D") {
        let number = |name: &str| node.get(name).try_to::<f64>().unwrap_or(0.0);
        let length = number("speed").max(0.0) * JET_ARROW_SECONDS;
        let lines = jet_arrow::<Space2>(DVec2::ZERO, DVec2::X, &[DVec2::Y], 0.5 * number("width"), length);
        for (a, b) in lines {
            overlay
                .draw_line_ex(xform * Vector2::from_core(a), xform * Vector2::from_core(b), JET_COLOUR)
                .width(2.0)
                .done();
        }
        let label = jet_label(number("rate"), node.get("enabled").try_to::<bool>().unwrap_or(true));
        if let Some(font) = overlay.get_theme_default_font() {
            let tip = xform * Vector2::new(length as f32, 0.0);
            overlay.draw_string(&font, tip + Vector2::new(6.0, -6.0), &label);
        }
    } else if let Ok(mut shape) = node.get("shape").try_to::<Gd<Shape2D>>() {
        // The shape draws itself into the overlay's canvas item, in the drain's frame.
        overlay.draw_set_transform_matrix(xform);
        shape.draw(overlay.get_canvas_item(), DRAIN_COLOUR);
        overlay.draw_set_transform_matrix(Transform2D::IDENTITY);
    }
}

/// Handles `event` over the canvas for the fluid node `node`: grabs, drags and releases a
/// handle. Returns whether it used the event (so the editor does not also select or move).
pub fn input(
    event: &Gd<InputEvent>,
    node: &Gd<Node2D>,
    dragging: &mut Option<Drag>,
    undo: &mut Gd<EditorUndoRedoManager>,
) -> bool {
    if !node.is_class("FluidSimulation2D") {
        return false;
    }
    let object = node.clone().upcast::<Object>();
    if let Ok(button) = event.clone().try_cast::<InputEventMouseButton>() {
        match (button.get_button_index(), button.is_pressed(), dragging.take()) {
            (MouseButton::LEFT, true, None) => {
                let at = button.get_position();
                let nearest = handles(node)
                    .into_iter()
                    .filter(|(_, p)| p.distance_to(at) <= GRAB_RADIUS)
                    .min_by(|a, b| a.1.distance_to(at).total_cmp(&b.1.distance_to(at)));
                let Some((id, _)) = nearest else {
                    return false;
                };
                let Some(before) = boxes::read::<Space2, Rect2>(&object, id) else {
                    return false;
                };
                *dragging = Some(Drag { id, before });
                true
            }
            (MouseButton::LEFT, false, Some(d)) => {
                boxes::commit::<Space2, Rect2>(undo, &object, d.id, d.before);
                true
            }
            (MouseButton::RIGHT, true, Some(d)) => {
                boxes::write::<Space2, Rect2>(&object, d.id, d.before);
                true
            }
            (_, _, d) => {
                let used = d.is_some();
                *dragging = d;
                used
            }
        }
    } else if let Ok(motion) = event.clone().try_cast::<InputEventMouseMotion>() {
        let Some(d) = dragging.as_ref() else {
            return false;
        };
        let local = to_screen(node).affine_inverse() * motion.get_position();
        boxes::write::<Space2, Rect2>(&object, d.id, drag(&d.before, d.id.handle, local.to_core()));
        true
    } else if let Ok(key) = event.clone().try_cast::<InputEventKey>() {
        if key.is_pressed() && key.get_keycode() == Key::ESCAPE {
            if let Some(d) = dragging.take() {
                boxes::write::<Space2, Rect2>(&object, d.id, d.before);
                return true;
            }
        }
        false
    } else {
        false
    }
}
