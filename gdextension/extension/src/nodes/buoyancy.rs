//! `FluidBuoyancy2D` / `FluidBuoyancy3D`: a child of any physics body that the water lifts and
//! drags through the fluid's field (`sph_core::Submersion::acceleration`). For a
//! `CharacterBody` it offers the velocity change each physics tick (and adds it to the body's
//! velocity with `apply_automatically`); for a `RigidBody` that the fluid does not push itself
//! (outside its `collision_mask`, or `two_way_coupling` off) it applies the same as a force. The
//! field it reads is two or three frames old on the GPU, at the resolution of its cells.

use godot::classes::{CharacterBody2D, CharacterBody3D, INode, Node, PhysicsBody2D, PhysicsBody3D};
use godot::classes::{RigidBody2D, RigidBody3D};
use godot::prelude::*;
use sph_core::{Space, Submersion};

use super::convert::GodotVector;
use super::generated::{FluidSimulation2D, FluidSimulation3D};

/// The submerged fraction past which a body counts as having entered the water.
const ENTER_FRACTION: f64 = 0.05;
/// The fraction under which it counts as having left it (below the entry's, so that a body
/// bobbing at the surface of a noisy field does not enter and leave every tick).
const EXIT_FRACTION: f64 = 0.01;

/// How long a body must stay under [`EXIT_FRACTION`] to count as having left (s): a body that
/// falls into the water throws it aside for a moment, and the field is a few frames late.
const EXIT_SECONDS: f64 = 0.25;

/// Whether a body is in the water, and how long it has been under [`EXIT_FRACTION`].
#[derive(Clone, Copy, Debug, Default)]
struct Wetness {
    in_fluid: bool,
    dry_for: f64,
}

impl Wetness {
    /// Takes a tick of `delta` seconds at `fraction` submerged, with the hysteresis of
    /// [`ENTER_FRACTION`], [`EXIT_FRACTION`] and [`EXIT_SECONDS`]: `Some(true)` when the body
    /// just entered, `Some(false)` when it just left.
    fn crossing(&mut self, fraction: f64, delta: f64) -> Option<bool> {
        if !self.in_fluid {
            self.in_fluid = fraction > ENTER_FRACTION;
            self.dry_for = 0.0;
            return self.in_fluid.then_some(true);
        }
        self.dry_for = if fraction > EXIT_FRACTION {
            0.0
        } else {
            self.dry_for + delta
        };
        (self.dry_for >= EXIT_SECONDS).then(|| {
            self.in_fluid = false;
            false
        })
    }
}

/// The acceleration of a body under `submersion` (see `Submersion::acceleration`): a body of
/// `density` (a character's), or of its mass over its shapes' volume (a rigid body's, `mass`).
fn acceleration<S: Space>(
    submersion: &Submersion<S>,
    water_density: f64,
    density: f64,
    mass: Option<f64>,
    gravity: S::Vector,
    velocity: S::Vector,
    drag: f64,
) -> S::Vector {
    let body_density = match mass {
        Some(m) if submersion.volume > 0.0 => m / submersion.volume,
        _ => density,
    };
    submersion.acceleration(water_density, body_density, gravity, velocity, drag)
}

/// One buoyancy class: `$class` for bodies `$body` in a fluid `$fluid`, vectors `$vector`.
macro_rules! buoyancy_node {
    ($class:ident, $fluid:ident, $body:ident, $character:ident, $rigid:ident, $vector:ident, $unit:literal, $density:literal, $default_density:literal) => {
        /// Makes its parent physics body float in a fluid node's water and drift with its current,
        /// from the fluid's coarse field (two or three frames old on the GPU; cells of about one
        /// smoothing radius). A character body gets the velocity change (`apply_automatically`
        /// adds it to `velocity` each physics tick); a rigid body that the fluid does not already
        /// push (outside its collision mask, or two-way coupling off) gets it as a force.
        #[derive(GodotClass)]
        #[class(init, base = Node)]
        pub struct $class {
            /// The fluid whose water acts on the body; empty: the first fluid node among the
            /// body's siblings.
            #[export]
            fluid: Option<Gd<$fluid>>,
            #[doc = concat!("A character body's density (", $density, ", 0 or more), against the fluid's water_density: below it the body floats. Rigid bodies use their mass over their shapes' volume.")]
            #[export(range = (0.0, 1000000.0, or_greater))]
            #[init(val = $default_density)]
            density: f64,
            /// How fast a submerged body takes the water's velocity (1/s, 0 or more): the drag's
            /// rate when fully under water, in proportion to the submerged fraction.
            #[export(range = (0.0, 100.0, or_greater))]
            #[init(val = 4.0)]
            drag: f64,
            /// Adds the velocity change to a character body's `velocity` each physics tick (off:
            /// read `get_velocity_change()` and use it in the body's own script).
            #[export]
            #[init(val = true)]
            apply_automatically: bool,
            wetness: Wetness,
            fraction: f64,
            velocity_change: $vector,
            base: Base<Node>,
        }

        #[godot_api]
        impl INode for $class {
            fn physics_process(&mut self, delta: f64) {
                self.tick(delta);
            }
        }

        #[godot_api]
        impl $class {
            /// Emitted when the body's submerged fraction rises past 0.05.
            #[signal]
            fn entered_fluid();
            /// Emitted when it has stayed under 0.01 for a quarter of a second.
            #[signal]
            fn exited_fluid();

            #[doc = concat!("The velocity change (", $unit, "/s) the water gave a character body in the last physics tick: buoyancy and drag. Zero for other bodies and out of the water.")]
            #[func]
            fn get_velocity_change(&self) -> $vector {
                self.velocity_change
            }

            /// The share of the body's shapes under water as of the last physics tick, 0 to 1.
            #[func]
            fn get_submerged_fraction(&self) -> f64 {
                self.fraction
            }

            /// Whether the body is in the water (between `entered_fluid` and `exited_fluid`).
            #[func]
            fn is_in_fluid(&self) -> bool {
                self.wetness.in_fluid
            }
        }

        impl $class {
            /// The fluid node: the one set, or the first among the body's siblings.
            fn find_fluid(&self, body: &Gd<$body>) -> Option<Gd<$fluid>> {
                if let Some(f) = &self.fluid {
                    return f.is_instance_valid().then(|| f.clone());
                }
                body.get_parent()?
                    .get_children()
                    .iter_shared()
                    .find_map(|n| n.try_cast::<$fluid>().ok())
            }

            fn tick(&mut self, delta: f64) {
                self.velocity_change = $vector::ZERO;
                let Some(body) = self.base().get_parent().and_then(|p| p.try_cast::<$body>().ok()) else {
                    return;
                };
                let Some(fluid) = self.find_fluid(&body) else {
                    return;
                };
                let (submersion, water_density, pushed) = {
                    let f = fluid.bind();
                    let pushed = f.two_way_coupling && body.get_collision_layer() & f.collision_mask != 0;
                    // The raw property: a value the node would replace acts as no water.
                    let water = if f.water_density.is_finite() { f.water_density.max(0.0) } else { 0.0 };
                    (f.body_submersion(&body), water, pushed)
                };
                self.fraction = submersion.map_or(0.0, |s| s.fraction());
                match self.wetness.crossing(self.fraction, delta) {
                    Some(true) => self.signals().entered_fluid().emit(),
                    Some(false) => self.signals().exited_fluid().emit(),
                    None => {}
                }
                let Some(submersion) = submersion else {
                    return;
                };
                let gravity = body.get_gravity().to_core();
                let drag = if self.drag.is_finite() { self.drag.max(0.0) } else { 0.0 };
                if let Ok(mut character) = body.clone().try_cast::<$character>() {
                    let velocity = character.get_velocity().to_core();
                    let a = acceleration(&submersion, water_density, self.density, None, gravity, velocity, drag);
                    self.velocity_change = $vector::from_core(a * delta);
                    if self.apply_automatically {
                        let v = character.get_velocity() + self.velocity_change;
                        character.set_velocity(v);
                    }
                } else if let Ok(mut rigid) = body.try_cast::<$rigid>() {
                    if pushed || rigid.is_freeze_enabled() {
                        return;
                    }
                    let mass = rigid.get_mass() as f64;
                    let velocity = rigid.get_linear_velocity().to_core();
                    let a = acceleration(&submersion, water_density, 0.0, Some(mass), gravity, velocity, drag);
                    rigid.apply_central_force($vector::from_core(a * mass));
                }
            }
        }
    };
}

buoyancy_node!(
    FluidBuoyancy2D,
    FluidSimulation2D,
    PhysicsBody2D,
    CharacterBody2D,
    RigidBody2D,
    Vector2,
    "px",
    "Godot mass per px²",
    0.0005
);
buoyancy_node!(
    FluidBuoyancy3D,
    FluidSimulation3D,
    PhysicsBody3D,
    CharacterBody3D,
    RigidBody3D,
    Vector3,
    "m",
    "Godot mass per m³",
    500.0
);

#[cfg(test)]
mod tests {
    use super::*;

    /// A body enters past 0.05, stays in down to 0.01 and through a moment under it, and leaves
    /// after a quarter of a second under it, once each (ticks of 0.1 s).
    #[test]
    fn entering_and_leaving_have_hysteresis() {
        let mut wetness = Wetness::default();
        let events: Vec<_> = [0.0, 0.03, 0.2, 0.04, 0.02, 0.005, 0.03, 0.005, 0.0, 0.0, 0.03]
            .iter()
            .map(|&f| wetness.crossing(f, 0.1))
            .collect();
        let expected = [
            None,
            None,
            Some(true),
            None,
            None,
            None,
            None,
            None,
            None,
            Some(false),
            None,
        ];
        assert_eq!(events, expected);
    }
}
