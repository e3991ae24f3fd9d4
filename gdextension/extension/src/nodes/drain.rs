//! `FluidDrain2D` / `FluidDrain3D`: shapes below a fluid node that take away every particle
//! inside them each frame, through the same removal as `remove_particles_in`, and count them.
//! The fluid node runs its drains before each frame's steps ([`drain`]), written once over the
//! dimension.

use godot::classes::{INode2D, INode3D, Node2D, Node3D, Shape2D, Shape3D};
use godot::prelude::*;
use sph_core::{Collider, Space, Space2, Space3};

use super::core::FluidNode;
use super::members::below;
use super::scene_colliders::{placed_shape_2d, placed_shape_3d};
use crate::sim::driver::Warning;

/// The group every drain joins.
pub const DRAIN_GROUP: &str = "sph_fluid_drains";

/// A drain below a fluid node, as that node sees it.
pub trait Drain<S: Space> {
    /// The node, whose id is its tally.
    fn id(&self) -> InstanceId;
    /// `FluidDrain2D 'Sink'`, for messages.
    fn label(&self) -> String;
    /// Its shape in the fluid's frame, or why there is none.
    fn shape(&self) -> Result<Collider<S>, String>;
    /// Takes the particles it has drained since the simulation started.
    fn set_drained(&mut self, count: u64);
}

/// Removes the particles inside the drains below `node` before the frame's steps.
pub fn drain<N: FluidNode>(node: &mut N) {
    let drains = node.drains();
    let core = node.core_mut();
    for d in drains {
        let Some(backend) = core.driver.backend_mut() else {
            return;
        };
        let result = d
            .shape()
            .and_then(|c| backend.remove_inside(&[c], Some(tally(d.as_ref()))));
        if let Err(why) = result {
            let message = format!("{}: {why}: it drains nothing", d.label());
            core.driver.warn_once(Warning::Drain(d.id()), message);
        }
    }
}

/// Gives each drain below `node` its count after a frame (on the GPU as of the latest
/// readback, a few frames old).
pub fn count<N: FluidNode>(node: &mut N) {
    let Some(backend) = node.core().driver.backend() else {
        return;
    };
    for mut d in node.drains() {
        d.set_drained(backend.drained(tally(d.as_ref())));
    }
}

/// The backend's tally of a drain: its node's id.
fn tally<S: Space>(d: &dyn Drain<S>) -> u64 {
    d.id().to_i64() as u64
}

/// A drain node with its frame to the fluid's, for one frame.
pub struct Bound<T: GodotClass, F> {
    node: Gd<T>,
    to_fluid: F,
}

/// One drain class `$class` (a `$base`, interface `$iface`, shapes `$shape` placed by
/// `$placed`) of the fluid `$fluid` (found by `$finder`).
macro_rules! drain_node {
    ($class:ident, $base:ident, $iface:ident, $fluid:ident, $finder:ident, $space:ty, $transform:ident, $shape:ident, $placed:ident, $kinds:literal) => {
        #[doc = concat!("Takes away every particle of the ", stringify!($fluid), " above it in the tree that is inside its shape, each frame, and counts them (get_drained_count()).")]
        #[derive(GodotClass)]
        #[class(init, base = $base)]
        pub struct $class {
            #[doc = concat!("The region that drains, placed by this node (", $kinds, ").")]
            #[export]
            shape: Option<Gd<$shape>>,
            drained: u64,
            base: Base<$base>,
        }

        #[godot_api]
        impl $iface for $class {
            fn enter_tree(&mut self) {
                self.base_mut().add_to_group(DRAIN_GROUP);
            }
        }

        #[godot_api]
        impl $class {
            /// Particles this drain has taken since the fluid's simulation started (on the GPU
            /// as of its latest readback, two or three frames late).
            #[func]
            fn get_drained_count(&self) -> i64 {
                self.drained as i64
            }
        }

        impl Drain<$space> for Bound<$class, $transform> {
            fn id(&self) -> InstanceId {
                self.node.instance_id()
            }

            fn label(&self) -> String {
                format!("{} '{}'", stringify!($class), self.node.get_name())
            }

            fn shape(&self) -> Result<Collider<$space>, String> {
                match self.node.bind().shape.clone() {
                    Some(shape) => $placed(shape, self.to_fluid),
                    None => Err("shape is empty".to_owned()),
                }
            }

            fn set_drained(&mut self, count: u64) {
                self.node.bind_mut().drained = count;
            }
        }

        /// The drains of `fluid`, in its frame.
        pub fn $finder(fluid: &Gd<$base>) -> Vec<Box<dyn Drain<$space>>> {
            let to_fluid = fluid.get_global_transform().affine_inverse();
            below::<$class>(&fluid.clone().upcast(), DRAIN_GROUP, stringify!($fluid))
                .into_iter()
                .map(|node| {
                    let to_fluid = to_fluid * node.get_global_transform();
                    Box::new(Bound { node, to_fluid }) as Box<dyn Drain<$space>>
                })
                .collect()
        }
    };
}

drain_node!(
    FluidDrain2D,
    Node2D,
    INode2D,
    FluidSimulation2D,
    drains_2d,
    Space2,
    Transform2D,
    Shape2D,
    placed_shape_2d,
    "a rectangle, circle or capsule"
);
drain_node!(
    FluidDrain3D,
    Node3D,
    INode3D,
    FluidSimulation3D,
    drains_3d,
    Space3,
    Transform3D,
    Shape3D,
    placed_shape_3d,
    "a box, sphere, capsule or cylinder"
);
