//! The physics bodies and level nodes of a scene tree, found by one walk of the tree and kept up
//! to date from its `node_added` and `node_removed` signals: a game that spawns and frees
//! things every frame costs a class check per node that comes or goes, not a walk of the tree.

use std::cell::{RefCell, RefMut};
use std::rc::Rc;

use godot::classes::{Node, SceneTree};
use godot::obj::Inherits;
use godot::prelude::*;

/// What is in the tree now.
struct Found<B: GodotClass> {
    bodies: Vec<Gd<B>>,
    levels: Vec<Gd<Node>>,
}

/// The bodies of class `B` and the nodes that `is_level` in one tree.
pub(super) struct Discovery<B: GodotClass> {
    tree: Gd<SceneTree>,
    found: Rc<RefCell<Found<B>>>,
    added: Callable,
    removed: Callable,
}

impl<B: GodotClass + Inherits<Node>> Discovery<B> {
    /// Walks `tree` once and follows it from then on.
    pub(super) fn new(mut tree: Gd<SceneTree>, is_level: fn(&Gd<Node>) -> bool) -> Self {
        let mut found = Found {
            bodies: Vec::new(),
            levels: Vec::new(),
        };
        if let Some(root) = tree.get_root() {
            walk(root.upcast(), &mut found, is_level);
        }
        let found = Rc::new(RefCell::new(found));
        let into = Rc::clone(&found);
        let added = Callable::from_fn("sph_fluid_node_added", move |args: &[&Variant]| {
            if let Some(node) = args.first().and_then(|v| v.try_to::<Gd<Node>>().ok()) {
                sort(node, &mut into.borrow_mut(), is_level);
            }
        });
        let from = Rc::clone(&found);
        let removed = Callable::from_fn("sph_fluid_node_removed", move |args: &[&Variant]| {
            if let Some(node) = args.first().and_then(|v| v.try_to::<Gd<Node>>().ok()) {
                let id = node.instance_id();
                let mut found: RefMut<Found<B>> = from.borrow_mut();
                found.bodies.retain(|b| b.instance_id() != id);
                found.levels.retain(|n| n.instance_id() != id);
            }
        });
        tree.connect("node_added", &added);
        tree.connect("node_removed", &removed);
        Discovery {
            tree,
            found,
            added,
            removed,
        }
    }

    /// Whether this follows `tree`.
    pub(super) fn follows(&self, tree: &Gd<SceneTree>) -> bool {
        self.tree == *tree
    }

    /// The bodies and level nodes in the tree now.
    pub(super) fn found(&self) -> (Vec<Gd<B>>, Vec<Gd<Node>>) {
        let found = self.found.borrow();
        (found.bodies.clone(), found.levels.clone())
    }
}

impl<B: GodotClass> Drop for Discovery<B> {
    fn drop(&mut self) {
        if self.tree.is_instance_valid() {
            for (signal, callable) in [("node_added", &self.added), ("node_removed", &self.removed)] {
                if self.tree.is_connected(signal, callable) {
                    self.tree.disconnect(signal, callable);
                }
            }
        }
    }
}

/// Files `node` as a body or a level node, if it is one.
fn sort<B: GodotClass + Inherits<Node>>(node: Gd<Node>, found: &mut Found<B>, is_level: fn(&Gd<Node>) -> bool) {
    if is_level(&node) {
        found.levels.push(node);
    } else if let Ok(body) = node.try_cast::<B>() {
        found.bodies.push(body);
    }
}

/// Files every node below `node`, in the tree's order.
fn walk<B: GodotClass + Inherits<Node>>(node: Gd<Node>, found: &mut Found<B>, is_level: fn(&Gd<Node>) -> bool) {
    for child in node.get_children().iter_shared() {
        sort(child.clone(), found, is_level);
        walk(child, found, is_level);
    }
}
