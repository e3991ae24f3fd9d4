//! The nodes that belong to a fluid node (its emitters and drains): those of a group below it,
//! found through the group without a walk of the tree, each belonging to the nearest fluid node
//! above it.

use godot::classes::Node;
use godot::obj::Inherits;
use godot::prelude::*;

/// The nodes of class `T` in `group` that belong to `fluid`: below it, and not below a nested
/// node of `fluid_class`.
pub fn below<T: GodotClass + Inherits<Node>>(fluid: &Gd<Node>, group: &str, fluid_class: &str) -> Vec<Gd<T>> {
    if !fluid.is_inside_tree() {
        return Vec::new();
    }
    let tree = fluid.get_tree();
    let owner = |n: &Gd<Node>| {
        let mut up = n.get_parent();
        while let Some(parent) = up {
            if parent == *fluid || parent.is_class(fluid_class) {
                return parent == *fluid;
            }
            up = parent.get_parent();
        }
        false
    };
    tree.get_nodes_in_group(group)
        .iter_shared()
        .filter(owner)
        .filter_map(|n| n.try_cast::<T>().ok())
        .collect()
}
