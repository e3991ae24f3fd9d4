//! The boxes of a fluid node that the editor's handles drag, over the dimension: the tank's
//! `bounds` and its spawner's `regions`, read and written through the properties (as the
//! inspector does), and a finished drag committed as one undoable action.

use godot::classes::{EditorUndoRedoManager, Object, Resource};
use godot::meta::{Element, GodotType};
use godot::prelude::*;
use sph_core::{Region, Space};

use super::handles::HandleId;
use crate::nodes::spawner::GodotRegion;

/// A box as Godot stores it: a `Rect2` or an `Aabb`.
pub trait GodotBox<S: Space>: GodotRegion<S> + Element + GodotType + FromGodot + ToGodot + Copy {}

impl<S: Space, T: GodotRegion<S> + Element + GodotType + FromGodot + ToGodot + Copy> GodotBox<S> for T {}

/// The spawner resource of `node`, if it has one.
fn spawner(node: &Gd<Object>) -> Option<Gd<Resource>> {
    node.get("spawner").try_to::<Gd<Resource>>().ok()
}

/// The spawner's regions.
fn regions<S: Space, B: GodotBox<S>>(spawner: &Gd<Resource>) -> Array<B> {
    spawner.get("regions").try_to::<Array<B>>().unwrap_or_default()
}

/// Every box the handles of `node` drag, as Godot stores them: the bounds, then each spawn
/// region.
pub fn all<S: Space, B: GodotBox<S>>(node: &Gd<Object>) -> Vec<B> {
    let mut out: Vec<B> = node.get("bounds").try_to::<B>().into_iter().collect();
    if let Some(s) = spawner(node) {
        out.extend(regions::<S, B>(&s).iter_shared());
    }
    out
}

/// The box handle `id` belongs to, in the core's types.
pub fn read<S: Space, B: GodotBox<S>>(node: &Gd<Object>, id: HandleId) -> Option<Region<S>> {
    let index = id.region.map_or(0, |r| r + 1);
    all::<S, B>(node).get(index).map(|&b| b.to_region())
}

/// Where a box is stored: the object, its property and the value it holds with `value` in
/// place of the box.
fn replaced<S: Space, B: GodotBox<S>>(
    node: &Gd<Object>,
    id: HandleId,
    value: Region<S>,
) -> Option<(Gd<Object>, &'static str, Variant)> {
    let value = B::from_region(value);
    match id.region {
        None => Some((node.clone(), "bounds", value.to_variant())),
        Some(i) => {
            let s = spawner(node)?;
            let old = regions::<S, B>(&s);
            if i >= old.len() {
                return None;
            }
            let array: Array<B> = old
                .iter_shared()
                .enumerate()
                .map(|(j, b)| if j == i { value } else { b })
                .collect();
            Some((s.upcast(), "regions", array.to_variant()))
        }
    }
}

/// Stores `value` as the box of handle `id` (a new `regions` array, which the node sees).
pub fn write<S: Space, B: GodotBox<S>>(node: &Gd<Object>, id: HandleId, value: Region<S>) {
    if let Some((mut target, property, v)) = replaced::<S, B>(node, id, value) {
        target.set(property, &v);
    }
}

/// Commits a finished drag of handle `id` as one action: redo keeps the box as it is now,
/// undo gives back `before` (the box when the drag began). The node's scene holds the action,
/// also for a spawner's regions.
pub fn commit<S: Space, B: GodotBox<S>>(
    undo: &mut Gd<EditorUndoRedoManager>,
    node: &Gd<Object>,
    id: HandleId,
    before: Region<S>,
) {
    let (Some(now), Some((target, property, old))) = (read::<S, B>(node, id), replaced::<S, B>(node, id, before))
    else {
        return;
    };
    let Some((_, _, new)) = replaced::<S, B>(node, id, now) else {
        return;
    };
    let name = match id.region {
        None => "Resize fluid bounds".to_owned(),
        Some(i) => format!("Resize spawn region {i}"),
    };
    undo.create_action_ex(&name).custom_context(node).done();
    undo.add_do_property(&target, property, &new);
    undo.add_undo_property(&target, property, &old);
    // The drag already set the new value.
    undo.commit_action_ex().execute(false).done();
}
