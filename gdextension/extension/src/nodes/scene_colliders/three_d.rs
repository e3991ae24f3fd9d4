//! The 3D side: `PhysicsBody3D`s and their `CollisionShape3D` children.

use glam::{DQuat, DVec3};
use godot::classes::{
    BoxShape3D, CapsuleShape3D, CollisionShape3D, ConvexPolygonShape3D, CylinderShape3D, Node3D, PhysicsBody3D,
    PhysicsServer3D, RigidBody3D, Shape3D, SphereShape3D, StaticBody3D, WorldBoundaryShape3D,
};
use godot::prelude::*;
use sph_core::{push_share, BodySum, Collider, Shape, Space3, MAX_PUSH_GRAVITIES, NO_BODY};

use crate::sim::driver::Warning;

use super::{Gathered, Tracker};

/// The colliders of a 3D fluid node's world.
pub struct SceneColliders3D {
    tracker: Tracker<Space3, PhysicsBody3D>,
    /// Godot mass units per fluid mass unit, as of the last gathering.
    mass_scale: f64,
}

fn dvec(v: Vector3) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn gvec(v: DVec3) -> Vector3 {
    Vector3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// A shape placed by `at` (its frame to the fluid's): its scale (z negative where `at` mirrors),
/// where its origin is and how it is turned.
fn placement(at: Transform3D) -> (DVec3, DVec3, [f64; 4]) {
    let [x, y, z] = at.basis.to_cols().map(dvec);
    let mirror = (at.basis.determinant() as f64).signum();
    let scale = DVec3::new(x.length(), y.length(), z.length() * mirror);
    let q = DQuat::from_mat3(&glam::DMat3::from_cols(x / scale.x, y / scale.y, z / scale.z)).normalize();
    (scale, dvec(at.origin), [q.x, q.y, q.z, q.w])
}

/// `shape` placed by `at` (its frame to the fluid's) as a still collider.
pub fn placed_shape(shape: Gd<Shape3D>, at: Transform3D) -> Result<Collider<Space3>, String> {
    let (scale, centre, rotation) = placement(at);
    Ok(Collider::fixed(shape_geometry(shape, scale)?, centre, rotation))
}

/// `shape` at `scale` (the node's scale on its axes, negative where mirrored) as the fluid's
/// geometry, or why it cannot be.
fn shape_geometry(shape: Gd<Shape3D>, scale: DVec3) -> Result<Shape<Space3>, String> {
    let size = scale.abs();
    let shape = match shape.try_cast::<SphereShape3D>() {
        Ok(s) => {
            return Ok(Shape::Ball {
                radius: s.get_radius() as f64 * size.max_element(),
            })
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<BoxShape3D>() {
        Ok(b) => {
            return Ok(Shape::Box {
                half_extents: dvec(b.get_size()) * 0.5 * size,
            })
        }
        Err(s) => s,
    };
    let radial = size.x.max(size.z);
    let shape = match shape.try_cast::<CapsuleShape3D>() {
        Ok(c) => {
            let radius = c.get_radius() as f64;
            return Ok(Shape::Capsule {
                radius: radius * radial,
                half_height: (c.get_height() as f64 * 0.5 - radius).max(0.0) * size.y,
            });
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<CylinderShape3D>() {
        Ok(c) => {
            return Ok(Shape::Cylinder {
                radius: c.get_radius() as f64 * radial,
                half_height: c.get_height() as f64 * 0.5 * size.y,
            })
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<ConvexPolygonShape3D>() {
        Ok(c) => {
            let points: Vec<DVec3> = c.get_points().as_slice().iter().map(|&p| dvec(p) * scale).collect();
            return Shape::convex_hull(&points).ok_or_else(|| "a convex shape with no volume".to_owned());
        }
        Err(s) => s,
    };
    match shape.try_cast::<WorldBoundaryShape3D>() {
        Ok(w) => {
            // The plane n.x = d under x' = S x: (S^-1 n).x' = d, normalised.
            let plane = w.get_plane();
            let n = dvec(plane.normal) / scale;
            let len = n.length().max(f64::MIN_POSITIVE);
            Ok(Shape::HalfSpace {
                normal: n / len,
                offset: plane.d as f64 / len,
            })
        }
        // Concave meshes and height maps would need a baked distance field.
        Err(s) => Err(format!("{} is not supported", s.get_class())),
    }
}

impl Default for SceneColliders3D {
    fn default() -> Self {
        Self {
            tracker: Tracker::default(),
            mass_scale: 1.0,
        }
    }
}

impl SceneColliders3D {
    /// The shapes of the bodies in `fluid`'s world on a layer of `mask`, in `fluid`'s frame,
    /// with their velocities; the rigid ones get push slots when `coupling` is on, and their
    /// pushes will be scaled by `mass_scale` (Godot mass per fluid mass unit).
    pub fn gather(&mut self, fluid: &Gd<Node3D>, mask: u32, coupling: bool, mass_scale: f64) -> Gathered<Space3> {
        self.mass_scale = mass_scale;
        let mut found = Gathered::default();
        if mask == 0 || !fluid.is_inside_tree() {
            return found;
        }
        let t = &mut self.tracker;
        let bodies = t.begin(&fluid.get_tree());
        let world = fluid.get_world_3d();
        let to_fluid = fluid.get_global_transform().affine_inverse();
        // Directions into the fluid's frame without its scale (angular velocities turn only).
        let turn_to_fluid = to_fluid.basis.orthonormalized();
        for body in bodies {
            if !body.is_inside_tree() || body.get_world_3d() != world || body.get_collision_layer() & mask == 0 {
                continue;
            }
            let rigid = body.clone().try_cast::<RigidBody3D>().ok();
            let slot = match &rigid {
                Some(r) if coupling && !r.is_freeze_enabled() => t.push_slot(body.instance_id()),
                _ => NO_BODY,
            };
            for node in body_shapes(&body) {
                let Some(shape) = node.get_shape() else {
                    continue;
                };
                let at = to_fluid * node.get_global_transform();
                let mirror = (at.basis.determinant() as f64).signum();
                let mut collider = match placed_shape(shape, at) {
                    Ok(c) => c,
                    Err(why) => {
                        let message = format!(
                            "collider '{}' of '{}': {why}; it is ignored",
                            node.get_name(),
                            body.get_name()
                        );
                        found
                            .messages
                            .push((Warning::UnsupportedShape(node.instance_id()), message));
                        continue;
                    }
                };
                if !t.fits(&collider.shape, found.colliders.len()) {
                    continue;
                }
                collider.body = slot;
                let motion = t.motion(node.instance_id(), collider.centre, collider.rotation);
                match &rigid {
                    Some(r) => {
                        collider.linear_velocity = dvec(to_fluid.basis * r.get_linear_velocity());
                        collider.angular_velocity = dvec(turn_to_fluid * r.get_angular_velocity()) * mirror;
                        let offset = PhysicsServer3D::singleton()
                            .body_get_direct_state(r.get_rid())
                            .map_or(Vector3::ZERO, |s| s.get_center_of_mass());
                        collider.centre_of_mass = dvec(to_fluid * (r.get_global_position() + offset));
                    }
                    None => {
                        if let Some((v, w)) = motion {
                            (collider.linear_velocity, collider.angular_velocity) = (v, w);
                        }
                        if let Ok(s) = body.clone().try_cast::<StaticBody3D>() {
                            collider.linear_velocity += dvec(to_fluid.basis * s.get_constant_linear_velocity());
                            collider.angular_velocity += dvec(turn_to_fluid * s.get_constant_angular_velocity());
                        }
                    }
                }
                found.colliders.push(collider);
            }
        }
        t.end(&mut found);
        found
    }

    /// Gives the rigid bodies what the fluid gave their slots (`pushes`, in `fluid`'s frame
    /// and mass units), times the last gathering's `mass_scale`, at most what brings
    /// each to the speed of the fluid that touched it and a few gravities over the time the
    /// pushes cover ([`push_share`]); what that holds back is mostly kept for the next frames.
    pub fn apply_pushes(&mut self, fluid: &Gd<Node3D>, pushes: Vec<BodySum<Space3>>) {
        let to_world = fluid.get_global_transform().basis;
        // An angular impulse r x J maps by the basis' cofactor matrix, det(B) B^-T.
        let cofactor = to_world.inverse().transposed() * to_world.determinant();
        let interval = self.tracker.push_interval();
        for (slot, sum) in pushes.into_iter().enumerate() {
            let Some(mut body) = self.tracker.slots.body::<RigidBody3D>(slot as u32) else {
                continue;
            };
            if !body.is_inside_tree() || body.is_freeze_enabled() {
                continue;
            }
            let sum = self.tracker.with_held(slot as u32, sum);
            let impulse = dvec(to_world * gvec(sum.impulse * self.mass_scale));
            let angular = dvec(cofactor * gvec(sum.angular_impulse * self.mass_scale));
            let share = sum.contact_velocity().map_or(1.0, |v| {
                let fluid_velocity = dvec(to_world * gvec(v));
                let velocity = dvec(body.get_linear_velocity());
                let allowance = MAX_PUSH_GRAVITIES * body.get_gravity().length() as f64 * interval;
                push_share::<Space3>(impulse, body.get_mass() as f64, velocity, fluid_velocity, allowance)
            });
            if impulse.is_finite() && angular.is_finite() {
                body.apply_central_impulse(gvec(impulse * share));
                body.apply_torque_impulse(gvec(angular * share));
                self.tracker.hold(slot as u32, &sum, share);
            }
        }
    }
}

/// The shapes of `body` in `fluid`'s frame, still (those that cannot be used left out).
pub fn body_colliders(fluid: &Gd<Node3D>, body: &Gd<PhysicsBody3D>) -> Vec<Collider<Space3>> {
    let to_fluid = fluid.get_global_transform().affine_inverse();
    body_shapes(body)
        .into_iter()
        .filter_map(|node| {
            let shape = node.get_shape()?;
            placed_shape(shape, to_fluid * node.get_global_transform()).ok()
        })
        .collect()
}

/// The enabled `CollisionShape3D` children of `body`.
fn body_shapes(body: &Gd<PhysicsBody3D>) -> Vec<Gd<CollisionShape3D>> {
    body.get_children()
        .iter_shared()
        .filter_map(|c| c.try_cast::<CollisionShape3D>().ok())
        .filter(|c| !c.is_disabled())
        .collect()
}
