//! The scene's physics bodies as colliders (2D): which bodies count, their shapes in the fluid
//! node's frame each frame, and the fluid's push given back to the rigid ones.

use std::collections::{HashMap, VecDeque};

use glam::{DVec2, DVec3};
use godot::classes::collision_polygon_2d::BuildMode;
use godot::classes::{
    CapsuleShape2D, CircleShape2D, CollisionPolygon2D, CollisionShape2D, ConcavePolygonShape2D, ConvexPolygonShape2D,
    Engine, Node, Node2D, PhysicsBody2D, PhysicsServer2D, RectangleShape2D, RigidBody2D, SegmentShape2D, Shape2D,
    StaticBody2D, WorldBoundaryShape2D,
};
use godot::prelude::*;
use sph_core::{Collider, Shape, Space2, MAX_COLLIDERS, MAX_COLLIDER_VERTICES, NO_BODY};

/// Physics frames between two scans of the tree for bodies when its node count stays the same
/// (a body added and another removed in one frame).
const RESCAN_FRAMES: u64 = 30;

/// Stable push slots for the bodies the fluid pushes: a body keeps its slot while it is in
/// range, and a freed slot is reused last (the readbacks that may still name it arrive a few
/// frames late).
#[derive(Default)]
struct BodySlots {
    by_body: HashMap<InstanceId, u32>,
    free: VecDeque<u32>,
    next: u32,
}

impl BodySlots {
    fn slot(&mut self, body: InstanceId) -> u32 {
        if let Some(&slot) = self.by_body.get(&body) {
            return slot;
        }
        let slot = self.free.pop_front().unwrap_or_else(|| {
            self.next += 1;
            self.next - 1
        });
        self.by_body.insert(body, slot);
        slot
    }

    /// Frees the slots of bodies not in `kept`.
    fn retain(&mut self, kept: &[InstanceId]) {
        let free = &mut self.free;
        self.by_body.retain(|body, slot| {
            let keep = kept.contains(body);
            if !keep {
                free.push_back(*slot);
            }
            keep
        });
    }

    fn body(&self, slot: u32) -> Option<InstanceId> {
        self.by_body.iter().find(|(_, &s)| s == slot).map(|(&b, _)| b)
    }
}

/// A shape node's last pose, for the velocity of bodies Godot does not give one for.
#[derive(Clone, Copy)]
struct Pose {
    centre: DVec2,
    angle: f64,
    frame: u64,
}

/// The colliders of a 2D fluid node's world.
#[derive(Default)]
pub struct SceneColliders2D {
    bodies: Vec<Gd<PhysicsBody2D>>,
    scanned: Option<(i32, u64)>,
    slots: BodySlots,
    poses: HashMap<InstanceId, Pose>,
}

/// What one gathering found, besides the colliders.
pub struct Gathered {
    /// The colliders, at most `MAX_COLLIDERS`.
    pub colliders: Vec<Collider<Space2>>,
    /// Complaints (limits passed, unsupported shapes), for the node's warn-once.
    pub messages: Vec<String>,
}

fn dvec(v: Vector2) -> DVec2 {
    DVec2::new(v.x as f64, v.y as f64)
}

fn gvec(v: DVec2) -> Vector2 {
    Vector2::new(v.x as f32, v.y as f32)
}

/// Every physics body under `node`.
fn collect_bodies(node: Gd<Node>, out: &mut Vec<Gd<PhysicsBody2D>>) {
    for child in node.get_children().iter_shared() {
        if let Ok(body) = child.clone().try_cast::<PhysicsBody2D>() {
            out.push(body);
        }
        collect_bodies(child, out);
    }
}

/// `shape` at `scale` (the node's scale on its x and y axes, negative where mirrored) as the
/// fluid's geometry, or why it cannot be.
fn shape_geometry(shape: Gd<Shape2D>, scale: DVec2) -> Result<Shape<Space2>, String> {
    let (sx, sy) = (scale.x.abs(), scale.y.abs());
    let points = |v: PackedVector2Array| v.as_slice().iter().map(|&p| dvec(p) * scale).collect::<Vec<_>>();
    let shape = match shape.try_cast::<CircleShape2D>() {
        Ok(c) => {
            return Ok(Shape::Ball {
                radius: c.get_radius() as f64 * sx.max(sy),
            })
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<RectangleShape2D>() {
        Ok(r) => {
            return Ok(Shape::Box {
                half_extents: dvec(r.get_size()) * 0.5 * DVec2::new(sx, sy),
            })
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<CapsuleShape2D>() {
        Ok(c) => {
            let radius = c.get_radius() as f64;
            return Ok(Shape::Capsule {
                radius: radius * sx,
                half_height: (c.get_height() as f64 * 0.5 - radius).max(0.0) * sy,
            });
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<SegmentShape2D>() {
        Ok(s) => {
            return Ok(Shape::Segments {
                points: vec![dvec(s.get_a()) * scale, dvec(s.get_b()) * scale],
            })
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<ConvexPolygonShape2D>() {
        Ok(p) => {
            return Ok(Shape::Polygon {
                vertices: points(p.get_points()),
            })
        }
        Err(s) => s,
    };
    let shape = match shape.try_cast::<ConcavePolygonShape2D>() {
        Ok(p) => {
            return Ok(Shape::Segments {
                points: points(p.get_segments()),
            })
        }
        Err(s) => s,
    };
    match shape.try_cast::<WorldBoundaryShape2D>() {
        Ok(w) => {
            // The plane n.x = d under x' = S x: (S^-1 n).x' = d, normalised.
            let n = dvec(w.get_normal()) / scale;
            let len = n.length().max(f64::MIN_POSITIVE);
            Ok(Shape::HalfSpace {
                normal: n / len,
                offset: w.get_distance() as f64 / len,
            })
        }
        Err(s) => Err(format!("{} is not supported", s.get_class())),
    }
}

impl SceneColliders2D {
    /// The shapes of the bodies in `fluid`'s world on a layer of `mask`, in `fluid`'s frame,
    /// with their velocities; the rigid ones get push slots when `coupling` is on.
    pub fn gather(&mut self, fluid: &Gd<Node2D>, mask: u32, coupling: bool) -> Gathered {
        let mut found = Gathered {
            colliders: Vec::new(),
            messages: Vec::new(),
        };
        if mask == 0 || !fluid.is_inside_tree() {
            self.bodies.clear();
            return found;
        }
        let tree = fluid.get_tree();
        let frame = Engine::singleton().get_physics_frames();
        let count = tree.get_node_count();
        if self
            .scanned
            .is_none_or(|(c, at)| c != count || frame >= at + RESCAN_FRAMES)
        {
            self.bodies.clear();
            if let Some(root) = tree.get_root() {
                collect_bodies(root.upcast(), &mut self.bodies);
            }
            self.scanned = Some((count, frame));
        }
        let tick = 1.0 / Engine::singleton().get_physics_ticks_per_second().max(1) as f64;
        let world = fluid.get_world_2d();
        let to_fluid = fluid.get_global_transform().affine_inverse();
        let (mut entries, mut shapes, mut pushed) = (0usize, 0usize, Vec::new());
        let mut seen_poses = Vec::new();
        self.bodies.retain(|b| b.is_instance_valid());
        for body in self.bodies.clone() {
            if !body.is_inside_tree() || body.get_world_2d() != world || body.get_collision_layer() & mask == 0 {
                continue;
            }
            let rigid = body.clone().try_cast::<RigidBody2D>().ok();
            let slot = match &rigid {
                Some(r) if coupling && !r.is_freeze_enabled() => {
                    pushed.push(body.instance_id());
                    self.slots.slot(body.instance_id())
                }
                _ => NO_BODY,
            };
            for (node, shape) in body_shapes(&body) {
                let at = to_fluid * node.get_global_transform();
                let scale = DVec2::new(
                    at.a.length() as f64,
                    at.b.length() as f64 * (at.determinant() as f64).signum(),
                );
                let geometry = match shape {
                    BodyShape::Shape(s) => shape_geometry(s, scale),
                    BodyShape::Polygon(outline, build) => {
                        let v: Vec<DVec2> = outline.as_slice().iter().map(|&p| dvec(p) * scale).collect();
                        Ok(match build {
                            BuildMode::SEGMENTS => Shape::Segments {
                                points: v
                                    .iter()
                                    .zip(v.iter().cycle().skip(1))
                                    .flat_map(|(&a, &b)| [a, b])
                                    .collect(),
                            },
                            _ => Shape::Polygon { vertices: v },
                        })
                    }
                };
                let geometry = match geometry {
                    Ok(g) => g,
                    Err(why) => {
                        found.messages.push(format!(
                            "collider '{}' of '{}': {why}; it is ignored",
                            node.get_name(),
                            body.get_name()
                        ));
                        continue;
                    }
                };
                shapes += 1;
                let table = geometry.table_entries().len();
                if found.colliders.len() >= MAX_COLLIDERS || entries + table > MAX_COLLIDER_VERTICES {
                    continue;
                }
                entries += table;
                let centre = dvec(at.origin);
                let angle = (at.a.y as f64).atan2(at.a.x as f64);
                let mut collider = Collider::fixed(geometry, centre, [angle.cos(), angle.sin(), 0.0, 0.0]);
                collider.body = slot;
                let id = node.instance_id();
                seen_poses.push(id);
                let previous = self.poses.insert(id, Pose { centre, angle, frame });
                match &rigid {
                    Some(r) => {
                        // Godot's velocities, in the fluid's frame (a mirrored frame turns the
                        // other way).
                        let spin = to_fluid.determinant().signum() as f64;
                        collider.linear_velocity = dvec(to_fluid.basis_xform(r.get_linear_velocity()));
                        collider.angular_velocity = DVec3::Z * (r.get_angular_velocity() as f64 * spin);
                        let offset = PhysicsServer2D::singleton()
                            .body_get_direct_state(r.get_rid())
                            .map_or(Vector2::ZERO, |s| s.get_center_of_mass());
                        collider.centre_of_mass = dvec(to_fluid * (r.get_global_position() + offset));
                    }
                    None => {
                        // The shape's own motion since the last frame that saw it.
                        if let Some(p) = previous.filter(|p| p.frame < frame) {
                            let dt = (frame - p.frame) as f64 * tick;
                            let turn = (angle - p.angle + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                                - std::f64::consts::PI;
                            collider.linear_velocity = (centre - p.centre) / dt;
                            collider.angular_velocity = DVec3::Z * (turn / dt);
                        }
                        if let Ok(s) = body.clone().try_cast::<StaticBody2D>() {
                            collider.linear_velocity += dvec(to_fluid.basis_xform(s.get_constant_linear_velocity()));
                            collider.angular_velocity.z += s.get_constant_angular_velocity() as f64;
                        }
                    }
                }
                found.colliders.push(collider);
            }
        }
        self.poses.retain(|id, _| seen_poses.contains(id));
        self.slots.retain(&pushed);
        if shapes > found.colliders.len() {
            found.messages.push(format!(
                "{shapes} collider shapes are in range, more than the {MAX_COLLIDERS} shapes with {MAX_COLLIDER_VERTICES} \
                 polygon vertices in all that the fluid takes: {} shapes are ignored",
                shapes - found.colliders.len()
            ));
        }
        found
    }

    /// Gives the rigid bodies what the fluid gave their slots (`pushes`, in `fluid`'s frame
    /// and mass units), times `mass_scale` (Godot mass per fluid mass unit).
    pub fn apply_pushes(&self, fluid: &Gd<Node2D>, pushes: Vec<(DVec2, DVec3)>, mass_scale: f64) {
        let to_world = fluid.get_global_transform();
        for (slot, (j, l)) in pushes.into_iter().enumerate() {
            let Some(mut body) = self
                .slots
                .body(slot as u32)
                .and_then(|id| Gd::<RigidBody2D>::try_from_instance_id(id).ok())
            else {
                continue;
            };
            if !body.is_inside_tree() || body.is_freeze_enabled() {
                continue;
            }
            let impulse = to_world.basis_xform(gvec(j * mass_scale));
            // An angular impulse scales with the frame's area (and turns with its mirror).
            let angular = l.z * mass_scale * to_world.determinant() as f64;
            if impulse.is_finite() && angular.is_finite() {
                body.apply_central_impulse_ex().impulse(impulse).done();
                body.apply_torque_impulse(angular as f32);
            }
        }
    }
}

/// One shape of a body: a shape resource, or a polygon outline with its build mode.
enum BodyShape {
    Shape(Gd<Shape2D>),
    Polygon(PackedVector2Array, BuildMode),
}

/// The enabled shapes of `body` (its CollisionShape2D and CollisionPolygon2D children) with
/// their nodes.
fn body_shapes(body: &Gd<PhysicsBody2D>) -> Vec<(Gd<Node2D>, BodyShape)> {
    let mut out = Vec::new();
    for child in body.get_children().iter_shared() {
        if let Ok(c) = child.clone().try_cast::<CollisionShape2D>() {
            if let (false, Some(shape)) = (c.is_disabled(), c.get_shape()) {
                out.push((c.upcast(), BodyShape::Shape(shape)));
            }
        } else if let Ok(p) = child.try_cast::<CollisionPolygon2D>() {
            let outline = p.get_polygon();
            if !p.is_disabled() && outline.len() >= 3 {
                let build = p.get_build_mode();
                out.push((p.upcast(), BodyShape::Polygon(outline, build)));
            }
        }
    }
    out
}
