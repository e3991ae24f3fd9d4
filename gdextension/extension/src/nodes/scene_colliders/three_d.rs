//! The 3D side: `PhysicsBody3D`s and their `CollisionShape3D` children.

use glam::{DQuat, DVec3};
use godot::classes::{
    BoxShape3D, CapsuleShape3D, CollisionPolygon3D, CollisionShape3D, ConcavePolygonShape3D, ConvexPolygonShape3D,
    CsgShape3D, CylinderShape3D, Geometry2D, GridMap, HeightMapShape3D, MeshLibrary, Node3D, PhysicsBody3D,
    PhysicsServer3D, RigidBody3D, Shape3D, SphereShape3D, StaticBody3D, WorldBoundaryShape3D,
};
use godot::prelude::*;
use sph_core::collider::LevelGeometry;
use sph_core::{push_share, BodySum, Collider, Shape, Space3, MAX_PUSH_GRAVITIES, NO_BODY};

use crate::sim::driver::Warning;

use super::level::{bits, Keeping, LevelGrids, LevelScale};
use super::{add_level_node, add_still_grids, in_reach, Gathered, Tracker};

/// The colliders of a 3D fluid node's world.
pub struct SceneColliders3D {
    tracker: Tracker<Space3, PhysicsBody3D>,
    levels: LevelGrids<Space3>,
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
        // Trimeshes and height maps are baked into distance grids (`level_shape`).
        Err(s) => Err(format!("{} is not supported", s.get_class())),
    }
}

impl Default for SceneColliders3D {
    fn default() -> Self {
        Self {
            tracker: Tracker::default(),
            levels: LevelGrids::default(),
            mass_scale: 1.0,
        }
    }
}

impl SceneColliders3D {
    /// The shapes of the bodies in `fluid`'s world on a layer of `mask` that come within the
    /// fluid's reach, in `fluid`'s frame, with their velocities (trimeshes and height maps
    /// as distance grids of `level`'s lengths), and the grid maps and CSG shapes with
    /// collision on those layers as distance grids; the rigid bodies get push slots when
    /// `coupling` is on, and their pushes will be scaled by `mass_scale` (Godot mass per
    /// fluid mass unit).
    pub fn gather(
        &mut self,
        fluid: &Gd<Node3D>,
        mask: u32,
        coupling: bool,
        mass_scale: f64,
        level: &LevelScale<Space3>,
    ) -> Gathered<Space3> {
        self.mass_scale = mass_scale;
        let mut found = Gathered::default();
        if mask == 0 || !fluid.is_inside_tree() {
            return found;
        }
        self.levels.begin();
        let t = &mut self.tracker;
        let (bodies, others) = t.begin(&fluid.get_tree(), |n| n.is_class("GridMap") || n.is_class("CSGShape3D"));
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
            let keeping = match body.clone().try_cast::<StaticBody3D>() {
                Err(_) => Keeping::Moving,
                Ok(s) if s.get_constant_linear_velocity() != Vector3::ZERO => Keeping::Still,
                Ok(s) if s.get_constant_angular_velocity() != Vector3::ZERO => Keeping::Still,
                Ok(_) => Keeping::Merged,
            };
            let polygons: Vec<Gd<Node3D>> = body
                .get_children()
                .iter_shared()
                .filter_map(|c| {
                    let p = c.try_cast::<CollisionPolygon3D>().ok()?;
                    (!p.is_disabled() && p.get_polygon().len() >= 3).then(|| p.upcast::<Node3D>())
                })
                .collect();
            let shapes = body_shapes(&body).into_iter().map(|n| n.upcast::<Node3D>());
            for node in shapes.chain(polygons) {
                let at = to_fluid * node.get_global_transform();
                let mirror = (at.basis.determinant() as f64).signum();
                let source = node.instance_id();
                let placed = match node.clone().try_cast::<CollisionShape3D>() {
                    Ok(s) => {
                        let Some(shape) = s.get_shape() else {
                            continue;
                        };
                        match level_shape(&mut self.levels, level, (source, &shape), at, keeping) {
                            Some(grid) => grid,
                            None => placed_shape(shape, at).map(Some),
                        }
                    }
                    Err(n) => match n.try_cast::<CollisionPolygon3D>() {
                        Ok(p) => prism(&mut self.levels, level, &p, at, keeping),
                        Err(_) => continue,
                    },
                };
                let mut collider = match placed {
                    Ok(Some(c)) => c,
                    Ok(None) => continue,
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
                if !in_reach(&collider, level.reach) || !t.fits(&collider.shape, found.colliders.len()) {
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
        for node in others {
            let Ok(node) = node.try_cast::<Node3D>() else {
                continue;
            };
            if !node.is_inside_tree() || node.get_world_3d() != world {
                continue;
            }
            let at = to_fluid * node.get_global_transform();
            let kept = level_node(&mut self.levels, level, &node, at, mask);
            add_level_node(t, (&node.upcast(), "the level node"), kept, level.reach, &mut found);
        }
        add_still_grids(t, &mut self.levels, level, &mut found);
        self.levels.end();
        found.level = self.levels.stats();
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

/// The fluid's reach in the frame of a shape placed by `at` (scale applied): the box around
/// its corners.
fn region_in(at: Transform3D, reach: (DVec3, DVec3)) -> (DVec3, DVec3) {
    let (scale, _, _) = placement(at);
    let inverse = at.affine_inverse();
    (0..8).fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), k| {
        let pick = |axis: usize, bit: usize| {
            if (k >> bit) & 1 == 0 {
                reach.0[axis]
            } else {
                reach.1[axis]
            }
        };
        let corner = dvec(inverse * gvec(DVec3::new(pick(0, 0), pick(1, 1), pick(2, 2)))) * scale;
        (lo.min(corner), hi.max(corner))
    })
}

/// Triangles from a flat list of their corners, scaled.
fn triangles(faces: &PackedVector3Array, scale: DVec3) -> Vec<[DVec3; 3]> {
    faces
        .as_slice()
        .chunks_exact(3)
        .map(|t| [dvec(t[0]) * scale, dvec(t[1]) * scale, dvec(t[2]) * scale])
        .collect()
}

/// A trimesh or a height map (of the shape node `source`) placed by `at`, kept as `keeping`
/// says (a height map joins the still field only standing up: it is solid below it along the
/// field's y): its own grid as a collider, `Ok(None)` when it joined the still field or no part
/// of it is in reach; `None` for the other shapes.
fn level_shape(
    levels: &mut LevelGrids<Space3>,
    scale: &LevelScale<Space3>,
    (source, shape): (InstanceId, &Gd<Shape3D>),
    at: Transform3D,
    keeping: Keeping,
) -> Option<Result<Option<Collider<Space3>>, String>> {
    let concave = shape.clone().try_cast::<ConcavePolygonShape3D>().ok();
    let height = shape.clone().try_cast::<HeightMapShape3D>().ok();
    if concave.is_none() && height.is_none() {
        return None;
    }
    let (size, centre, rotation) = placement(at);
    let keeping = levels.keeping(source, keeping, transform_bits(at));
    let (region, place) = bake_region(at, size, scale, keeping == Keeping::Moving);
    let key = (levels.changes(shape.clone().upcast()), place);
    let build = || {
        let mut geometry = LevelGeometry::new();
        if let Some(c) = &concave {
            geometry.add_mesh(&triangles(&c.get_faces(), size), scale.thin);
        } else if let Some(h) = &height {
            geometry.add_height_field(&height_map_triangles(h, size, scale.band + scale.shell));
        }
        Ok(geometry)
    };
    let upright = height.is_none() || (DQuat::from_array(rotation) * DVec3::Y).y > 1.0 - 1e-9;
    let keeping = if keeping == Keeping::Merged && !upright {
        Keeping::Still
    } else {
        keeping
    };
    Some(levels.keep((source, keeping), scale, key, (centre, rotation), region, build))
}

/// A height map's surface as triangles, two per cell (the map is centred on its origin, one unit
/// a cell, before `scale`), with a skirt of `skirt` around it at its edges' heights: a tank wall
/// standing on the map's edge leaves no gap under it.
fn height_map_triangles(map: &Gd<HeightMapShape3D>, scale: DVec3, skirt: f64) -> Vec<[DVec3; 3]> {
    let (w, d) = (map.get_map_width().max(0) as usize, map.get_map_depth().max(0) as usize);
    let data = map.get_map_data();
    let heights = data.as_slice();
    if w < 2 || d < 2 || heights.len() < w * d {
        return Vec::new();
    }
    // Index 0 and w + 1 (d + 1) are the skirt, at the edge's height.
    let coordinate = |k: usize, n: usize, scale: f64| {
        let inner = k.clamp(1, n) as f64 - 1.0 - (n - 1) as f64 * 0.5;
        let out = if k == 0 {
            -skirt
        } else if k == n + 1 {
            skirt
        } else {
            0.0
        };
        inner * scale + out
    };
    let point = |i: usize, j: usize| {
        let y = heights[(j.clamp(1, d) - 1) * w + i.clamp(1, w) - 1] as f64 * scale.y;
        DVec3::new(coordinate(i, w, scale.x), y, coordinate(j, d, scale.z))
    };
    let mut out = Vec::with_capacity((w + 1) * (d + 1) * 2);
    for j in 0..d + 1 {
        for i in 0..w + 1 {
            let (a, b, c, e) = (point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1));
            out.push([a, b, c]);
            out.push([a, c, e]);
        }
    }
    out
}

/// A `CollisionPolygon3D` (its outline in the xy plane, extruded `depth` along z about it)
/// placed by `at` as its closed prism, kept as [`level_shape`] keeps a trimesh.
fn prism(
    levels: &mut LevelGrids<Space3>,
    scale: &LevelScale<Space3>,
    polygon: &Gd<CollisionPolygon3D>,
    at: Transform3D,
    keeping: Keeping,
) -> Result<Option<Collider<Space3>>, String> {
    let (size, centre, rotation) = placement(at);
    let keeping = levels.keeping(polygon.instance_id(), keeping, transform_bits(at));
    let outline = polygon.get_polygon();
    let half = polygon.get_depth() as f64 * 0.5;
    let (region, place) = bake_region(at, size, scale, keeping == Keeping::Moving);
    let points: Vec<f32> = outline.as_slice().iter().flat_map(|v| [v.x, v.y]).collect();
    let key = (bits(&points), bits(&[half as f32]), place);
    let build = || {
        let corners = Geometry2D::singleton().triangulate_polygon(&outline);
        if corners.is_empty() {
            return Err("its polygon cannot be triangulated (it crosses itself)".to_owned());
        }
        let at_depth = |v: Vector2, z: f64| DVec3::new(v.x as f64, v.y as f64, z) * size;
        let o = outline.as_slice();
        let mut triangles: Vec<[DVec3; 3]> = Vec::new();
        for t in corners.as_slice().chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|k| o[k as usize]);
            triangles.push([at_depth(a, half), at_depth(b, half), at_depth(c, half)]);
            triangles.push([at_depth(a, -half), at_depth(c, -half), at_depth(b, -half)]);
        }
        for k in 0..o.len() {
            let (a, b) = (o[k], o[(k + 1) % o.len()]);
            let (a0, b0, a1, b1) = (
                at_depth(a, -half),
                at_depth(b, -half),
                at_depth(a, half),
                at_depth(b, half),
            );
            triangles.push([a0, b0, b1]);
            triangles.push([a0, b1, a1]);
        }
        let mut geometry = LevelGeometry::new();
        geometry.add_mesh(&triangles, scale.thin);
        Ok(geometry)
    };
    levels.keep(
        (polygon.instance_id(), keeping),
        scale,
        key,
        (centre, rotation),
        region,
        build,
    )
}

/// What a source placed by `at` (scale `size`) is baked over, and the numbers of its place that
/// key the bake: a still one over the fluid's reach, keyed by `at`; a `moving` one whole, keyed by
/// its scale only.
fn bake_region(at: Transform3D, size: DVec3, scale: &LevelScale<Space3>, moving: bool) -> ((DVec3, DVec3), Vec<u32>) {
    if moving {
        let scaled = transform_bits(Transform3D::new(Basis::from_scale(gvec(size)), Vector3::ZERO));
        ((DVec3::NEG_INFINITY, DVec3::INFINITY), scaled)
    } else {
        (region_in(at, scale.reach), transform_bits(at))
    }
}

/// A transform's numbers, for keys.
fn transform_bits(at: Transform3D) -> Vec<u32> {
    let [x, y, z] = at.basis.to_cols();
    bits(&[
        x.x,
        x.y,
        x.z,
        y.x,
        y.y,
        y.z,
        z.x,
        z.y,
        z.z,
        at.origin.x,
        at.origin.y,
        at.origin.z,
    ])
}

/// A grid map's cells, or a root CSG shape with collision, on a layer of `mask`, placed by
/// `at`: into the still field, or on a grid of its own as a collider when a script moves it
/// (nothing for a node of neither kind).
fn level_node(
    levels: &mut LevelGrids<Space3>,
    scale: &LevelScale<Space3>,
    node: &Gd<Node3D>,
    at: Transform3D,
    mask: u32,
) -> Result<Option<Collider<Space3>>, String> {
    let (size, centre, rotation) = placement(at);
    let keeping = levels.keeping(node.instance_id(), Keeping::Merged, transform_bits(at));
    let (region, place) = bake_region(at, size, scale, keeping == Keeping::Moving);
    let kept = (node.instance_id(), keeping);
    if let Ok(map) = node.clone().try_cast::<GridMap>() {
        let Some(library) = map.get_mesh_library().filter(|_| map.get_collision_layer() & mask != 0) else {
            return Ok(None);
        };
        let key = (
            levels.changes(map.clone().upcast()),
            levels.changes(library.clone().upcast()),
            levels.polled(map.instance_id(), || cells_fingerprint(&map, &library)),
            place,
        );
        levels.keep(kept, scale, key, (centre, rotation), region, || {
            let mut geometry = LevelGeometry::new();
            for cell in map.get_used_cells().iter_shared() {
                let item = map.get_cell_item(cell);
                let place = Transform3D::new(map.get_cell_item_basis(cell), map.map_to_local(cell));
                let shapes = library.get_item_shapes(item);
                // [shape, transform, shape, transform, ...]
                for pair in shapes.iter_shared().collect::<Vec<_>>().chunks_exact(2) {
                    let (Ok(shape), Ok(local)) = (pair[0].try_to::<Gd<Shape3D>>(), pair[1].try_to::<Transform3D>())
                    else {
                        continue;
                    };
                    let within = Transform3D::new(Basis::from_scale(gvec(size)), Vector3::ZERO) * place * local;
                    add_shape(&mut geometry, shape, within, scale.thin);
                }
            }
            Ok(geometry)
        })
    } else if let Ok(csg) = node.clone().try_cast::<CsgShape3D>() {
        if !csg.is_root_shape() || !csg.is_using_collision() || csg.get_collision_layer() & mask == 0 {
            return Ok(None);
        }
        // A CSG shape's result changes with its children's: its own faces are the key.
        let Some(baked) = csg.clone().bake_collision_shape() else {
            return Ok(None);
        };
        let faces = baked.get_faces();
        let key = (
            bits(
                &faces
                    .as_slice()
                    .iter()
                    .flat_map(|v| [v.x, v.y, v.z])
                    .collect::<Vec<_>>(),
            ),
            place,
        );
        levels.keep(kept, scale, key, (centre, rotation), region, || {
            let mut geometry = LevelGeometry::new();
            geometry.add_mesh(&triangles(&faces, size), scale.thin);
            Ok(geometry)
        })
    } else {
        Ok(None)
    }
}

/// A fingerprint of which item each of `map`'s cells holds, the same in any order, and the
/// cells read: Godot says nothing when `set_cell_item()` changes a cell (its `changed` is the
/// mesh library's), so the cells are compared. A cell turned in place keeps it.
fn cells_fingerprint(map: &Gd<GridMap>, library: &Gd<MeshLibrary>) -> (u64, usize) {
    let (mut sum, mut cells) = (0u64, 0);
    for item in library.get_item_list().as_slice() {
        for cell in map.get_used_cells_by_item(*item).iter_shared() {
            // FNV-1a over the four numbers, then splitmix64's finish: a sum of well-mixed words.
            let mut h = 0xcbf2_9ce4_8422_2325u64;
            for v in [*item, cell.x, cell.y, cell.z] {
                h = (h ^ v as u32 as u64).wrapping_mul(0x0100_0000_01b3);
            }
            h = (h ^ h >> 30).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            h = (h ^ h >> 27).wrapping_mul(0x94d0_49bb_1331_11eb);
            sum = sum.wrapping_add(h ^ h >> 31);
            cells += 1;
        }
    }
    (sum, cells)
}

/// One of a grid map item's shapes, placed by `within` (the item's frame to the grid's,
/// scaled), into `geometry`: a trimesh as triangles, an analytic shape as itself.
fn add_shape(geometry: &mut LevelGeometry<Space3>, shape: Gd<Shape3D>, within: Transform3D, thin: f64) {
    if let Ok(c) = shape.clone().try_cast::<ConcavePolygonShape3D>() {
        let faces: Vec<[DVec3; 3]> = c
            .get_faces()
            .as_slice()
            .chunks_exact(3)
            .map(|t| [dvec(within * t[0]), dvec(within * t[1]), dvec(within * t[2])])
            .collect();
        geometry.add_mesh(&faces, thin);
    } else if let Ok(collider) = placed_shape(shape, within) {
        geometry.add_shape(collider.shape, collider.centre, collider.rotation);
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
