//! The 2D side: `PhysicsBody2D`s and their `CollisionShape2D` and `CollisionPolygon2D`
//! children.

use glam::{DVec2, DVec3};
use godot::classes::collision_polygon_2d::BuildMode;
use godot::classes::tile_set::TileShape;
use godot::classes::{
    CapsuleShape2D, CircleShape2D, CollisionPolygon2D, CollisionShape2D, ConcavePolygonShape2D, ConvexPolygonShape2D,
    Node2D, PhysicsBody2D, PhysicsServer2D, RectangleShape2D, RigidBody2D, SegmentShape2D, Shape2D, StaticBody2D,
    TileMapLayer, TileSet, TileSetAtlasSource, WorldBoundaryShape2D,
};
use godot::prelude::*;
use sph_core::collider::LevelGeometry;
use sph_core::{push_share, BodySum, Collider, Shape, Space2, MAX_PUSH_GRAVITIES, NO_BODY};
use std::collections::HashMap;

use crate::sim::driver::Warning;

use super::level::{Keeping, LevelGrids, LevelScale};
use super::{add_level_node, add_still_grids, in_reach, Gathered, Tracker};

/// The colliders of a 2D fluid node's world.
pub struct SceneColliders2D {
    tracker: Tracker<Space2, PhysicsBody2D>,
    levels: LevelGrids<Space2>,
    /// Godot mass units per fluid mass unit, as of the last gathering.
    mass_scale: f64,
}

fn dvec(v: Vector2) -> DVec2 {
    DVec2::new(v.x as f64, v.y as f64)
}

fn gvec(v: DVec2) -> Vector2 {
    Vector2::new(v.x as f32, v.y as f32)
}

/// A shape placed by `at` (its frame to the fluid's): its scale (y negative where `at` mirrors),
/// where its origin is and how it is turned.
fn placement(at: Transform2D) -> (DVec2, DVec2, [f64; 4]) {
    let scale = DVec2::new(
        at.a.length() as f64,
        at.b.length() as f64 * (at.determinant() as f64).signum(),
    );
    let angle = (at.a.y as f64).atan2(at.a.x as f64);
    (scale, dvec(at.origin), [angle.cos(), angle.sin(), 0.0, 0.0])
}

/// `shape` placed by `at` (its frame to the fluid's) as a still collider.
pub fn placed_shape(shape: Gd<Shape2D>, at: Transform2D) -> Result<Collider<Space2>, String> {
    let (scale, centre, rotation) = placement(at);
    Ok(Collider::fixed(shape_geometry(shape, scale)?, centre, rotation))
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

impl Default for SceneColliders2D {
    fn default() -> Self {
        Self {
            tracker: Tracker::default(),
            levels: LevelGrids::default(),
            mass_scale: 1.0,
        }
    }
}

impl SceneColliders2D {
    /// The shapes of the bodies in `fluid`'s world on a layer of `mask` that come within the
    /// fluid's reach, in `fluid`'s frame, with their velocities, and the tile layers' tiles
    /// on those layers as distance grids of `level`'s lengths; the rigid bodies get push
    /// slots when `coupling` is on, and their pushes will be scaled by `mass_scale` (Godot
    /// mass per fluid mass unit).
    pub fn gather(
        &mut self,
        fluid: &Gd<Node2D>,
        mask: u32,
        coupling: bool,
        mass_scale: f64,
        level: &LevelScale<Space2>,
    ) -> Gathered<Space2> {
        self.mass_scale = mass_scale;
        let mut found = Gathered::default();
        if mask == 0 || !fluid.is_inside_tree() {
            return found;
        }
        self.levels.begin();
        let t = &mut self.tracker;
        let (bodies, layers) = t.begin(&fluid.get_tree(), |n| n.is_class("TileMapLayer"));
        let world = fluid.get_world_2d();
        let to_fluid = fluid.get_global_transform().affine_inverse();
        for body in bodies {
            if !body.is_inside_tree() || body.get_world_2d() != world || body.get_collision_layer() & mask == 0 {
                continue;
            }
            let rigid = body.clone().try_cast::<RigidBody2D>().ok();
            let slot = match &rigid {
                Some(r) if coupling && !r.is_freeze_enabled() => t.push_slot(body.instance_id()),
                _ => NO_BODY,
            };
            let keeping = match body.clone().try_cast::<StaticBody2D>() {
                Err(_) => Keeping::Moving,
                Ok(s) if s.get_constant_linear_velocity() != Vector2::ZERO => Keeping::Still,
                Ok(s) if s.get_constant_angular_velocity() != 0.0 => Keeping::Still,
                Ok(_) => Keeping::Merged,
            };
            for (node, shape) in body_shapes(&body) {
                let placed = place(to_fluid * node.get_global_transform(), shape)
                    .and_then(|c| large_as_level(&mut self.levels, level, node.instance_id(), c, keeping));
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
                        // The shape's own motion since the last frame, plus a static body's
                        // constant velocity (a conveyor).
                        if let Some((v, w)) = motion {
                            (collider.linear_velocity, collider.angular_velocity) = (v, w);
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
        for layer in layers.into_iter().filter_map(|n| n.try_cast::<TileMapLayer>().ok()) {
            if !layer.is_inside_tree() || layer.get_world_2d() != world {
                continue;
            }
            let at = to_fluid * layer.get_global_transform();
            let kept = tile_layer(&mut self.levels, level, &layer, at, mask);
            add_level_node(t, (&layer.upcast(), "the tiles of"), kept, level.reach, &mut found);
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
    pub fn apply_pushes(&mut self, fluid: &Gd<Node2D>, pushes: Vec<BodySum<Space2>>) {
        let to_world = fluid.get_global_transform();
        let interval = self.tracker.push_interval();
        for (slot, sum) in pushes.into_iter().enumerate() {
            let Some(mut body) = self.tracker.slots.body::<RigidBody2D>(slot as u32) else {
                continue;
            };
            if !body.is_inside_tree() || body.is_freeze_enabled() {
                continue;
            }
            let sum = self.tracker.with_held(slot as u32, sum);
            let impulse = dvec(to_world.basis_xform(gvec(sum.impulse * self.mass_scale)));
            // An angular impulse scales with the frame's area (and turns with its mirror).
            let angular = sum.angular_impulse.z * self.mass_scale * to_world.determinant() as f64;
            let share = sum.contact_velocity().map_or(1.0, |v| {
                let fluid_velocity = dvec(to_world.basis_xform(gvec(v)));
                let velocity = dvec(body.get_linear_velocity());
                let allowance = MAX_PUSH_GRAVITIES * body.get_gravity().length() as f64 * interval;
                push_share::<Space2>(impulse, body.get_mass() as f64, velocity, fluid_velocity, allowance)
            });
            if impulse.is_finite() && angular.is_finite() {
                body.apply_central_impulse_ex().impulse(gvec(impulse * share)).done();
                body.apply_torque_impulse((angular * share) as f32);
                self.tracker.hold(slot as u32, &sum, share);
            }
        }
    }
}

/// The shapes of `body` in `fluid`'s frame, still (those that cannot be used left out).
pub fn body_colliders(fluid: &Gd<Node2D>, body: &Gd<PhysicsBody2D>) -> Vec<Collider<Space2>> {
    let to_fluid = fluid.get_global_transform().affine_inverse();
    body_shapes(body)
        .into_iter()
        .filter_map(|(node, shape)| place(to_fluid * node.get_global_transform(), shape).ok())
        .collect()
}

/// A shape placed by `at` (the shape node's transform in the fluid's frame), still.
fn place(at: Transform2D, shape: BodyShape) -> Result<Collider<Space2>, String> {
    let (scale, centre, rotation) = placement(at);
    let geometry = match shape {
        BodyShape::Shape(s) => shape_geometry(s, scale)?,
        BodyShape::Polygon(outline, build) => {
            let v: Vec<DVec2> = outline.as_slice().iter().map(|&p| dvec(p) * scale).collect();
            match build {
                BuildMode::SEGMENTS => Shape::Segments {
                    points: v
                        .iter()
                        .zip(v.iter().cycle().skip(1))
                        .flat_map(|(&a, &b)| [a, b])
                        .collect(),
                },
                _ => Shape::Polygon { vertices: v },
            }
        }
    };
    Ok(Collider::fixed(geometry, centre, rotation))
}

/// The tiles of `layer` (placed by `at`, its frame to the fluid's) on the physics layers that
/// meet `mask`: those within the fluid's reach into the still field (read again only when the
/// layer, its tile set or its place changes), or all of them on a grid of their own when the
/// layer moves (a moving platform), as a collider.
fn tile_layer(
    levels: &mut LevelGrids<Space2>,
    scale: &LevelScale<Space2>,
    layer: &Gd<TileMapLayer>,
    at: Transform2D,
    mask: u32,
) -> Result<Option<Collider<Space2>>, String> {
    let Some(set) = layer.get_tile_set() else {
        return Ok(None);
    };
    let physics: Vec<i32> = (0..set.get_physics_layers_count())
        .filter(|&i| set.get_physics_layer_collision_layer(i) & mask != 0)
        .collect();
    if physics.is_empty() || !layer.is_collision_enabled() {
        return Ok(None);
    }
    let (size, centre, rotation) = placement(at);
    let source = layer.instance_id();
    let place = super::level::bits(&[at.a.x, at.a.y, at.b.x, at.b.y, at.origin.x, at.origin.y]);
    let keeping = levels.keeping(source, Keeping::Merged, &place);
    let moving = keeping == Keeping::Moving;
    let region = if moving {
        (DVec2::NEG_INFINITY, DVec2::INFINITY)
    } else {
        region_in(centre, rotation, scale.reach)
    };
    let changes = (
        levels.changes(layer.clone().upcast()),
        levels.changes(set.clone().upcast()),
    );
    // A moving layer's grid is kept while only its place changes.
    let key = (
        changes,
        if moving {
            super::level::bits(&[size.x as f32, size.y as f32])
        } else {
            place
        },
        mask,
    );
    let build = || {
        let tile = DVec2::new(set.get_tile_size().x as f64, set.get_tile_size().y as f64) * size.abs();
        let reach = tile.length() + scale.band + scale.shell;
        let polygons = tile_polygons(layer, &set, &physics, size, region, reach);
        let mut geometry = LevelGeometry::new();
        geometry.add_polygons(&polygons, scale.thin);
        Ok(geometry)
    };
    levels.keep((source, keeping), scale, key, (centre, rotation), region, build)
}

/// The collision polygons of `layer`'s tiles on the `physics` layers whose middles lie within
/// `reach` of `region` (the layer's frame, scaled by `size`). Square tiles are placed without
/// asking Godot where each cell is, and each kind of tile (its source, atlas coordinates and
/// alternative, which holds its flips) has its outlines read once: a large layer costs little
/// more than reading its cells' ids.
fn tile_polygons(
    layer: &Gd<TileMapLayer>,
    set: &Gd<TileSet>,
    physics: &[i32],
    size: DVec2,
    region: (DVec2, DVec2),
    reach: f64,
) -> Vec<Vec<DVec2>> {
    let tile = DVec2::new(set.get_tile_size().x as f64, set.get_tile_size().y as f64);
    let cells = layer.get_used_cells();
    let middle_of = |c: Vector2i| (DVec2::new(c.x as f64, c.y as f64) + 0.5) * tile;
    // Where Godot's map_to_local puts square tiles, checked on one cell.
    let square = set.get_tile_shape() == TileShape::SQUARE
        && cells
            .get(0)
            .is_none_or(|c| (dvec(layer.map_to_local(c)) - middle_of(c)).length() <= 1e-6 * tile.length());
    let mut kinds: HashMap<(i32, Vector2i, i32), Vec<Vec<DVec2>>> = HashMap::new();
    let mut polygons = Vec::new();
    for cell in cells.iter_shared() {
        let local = if square {
            middle_of(cell)
        } else {
            dvec(layer.map_to_local(cell))
        };
        let middle = local * size;
        if (middle - middle.clamp(region.0, region.1)).length() > reach {
            continue;
        }
        let flags = layer.get_cell_alternative_tile(cell);
        let kind = (layer.get_cell_source_id(cell), layer.get_cell_atlas_coords(cell), flags);
        let outlines = kinds
            .entry(kind)
            .or_insert_with(|| tile_outlines(layer, cell, physics, flags));
        polygons.extend(outlines.iter().map(|o| o.iter().map(|&v| middle + v * size).collect()));
    }
    polygons
}

/// The collision outlines of the tile at `cell` on the `physics` layers, in the tile's frame,
/// transposed and flipped as its alternative's `flags` say.
fn tile_outlines(layer: &Gd<TileMapLayer>, cell: Vector2i, physics: &[i32], flags: i32) -> Vec<Vec<DVec2>> {
    let Some(data) = layer.get_cell_tile_data(cell) else {
        return Vec::new();
    };
    let transposed = flags & TileSetAtlasSource::TRANSFORM_TRANSPOSE != 0;
    let flip_h = flags & TileSetAtlasSource::TRANSFORM_FLIP_H != 0;
    let flip_v = flags & TileSetAtlasSource::TRANSFORM_FLIP_V != 0;
    let mut outlines = Vec::new();
    for &l in physics {
        for p in 0..data.get_collision_polygons_count(l) {
            let outline = data.get_collision_polygon_points(l, p);
            outlines.push(
                outline
                    .as_slice()
                    .iter()
                    .map(|&v| {
                        let mut v = dvec(v);
                        if transposed {
                            v = DVec2::new(v.y, v.x);
                        }
                        if flip_h {
                            v.x = -v.x;
                        }
                        if flip_v {
                            v.y = -v.y;
                        }
                        v
                    })
                    .collect(),
            );
        }
    }
    outlines
}

/// The fluid's reach in the frame of a shape at `centre` turned by `rotation` (scale applied):
/// the box around its corners.
fn region_in(centre: DVec2, rotation: [f64; 4], (lo, hi): (DVec2, DVec2)) -> (DVec2, DVec2) {
    let (cos, sin) = (rotation[0], rotation[1]);
    let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)].map(|c| {
        let d = c - centre;
        DVec2::new(cos * d.x + sin * d.y, -sin * d.x + cos * d.y)
    });
    corners
        .iter()
        .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(a, b), &c| {
            (a.min(c), b.max(c))
        })
}

/// Polygons and segment sets with more entries than this are baked into distance grids: a
/// grid's few reads cost less than walking their edges, and they take no room in the table.
const LEVEL_ENTRIES: usize = 64;

/// `collider` (of the shape node `source`) as level geometry when it is a polygon or a set of
/// segments with more than `LEVEL_ENTRIES` entries, kept as `keeping` says: into the still
/// field, or as a grid of its own of the part in the fluid's reach or, on a moving body, of
/// the whole shape (`None` when it joined the field or nothing of it is in reach); else itself.
fn large_as_level(
    levels: &mut LevelGrids<Space2>,
    scale: &LevelScale<Space2>,
    source: InstanceId,
    collider: Collider<Space2>,
    keeping: Keeping,
) -> Result<Option<Collider<Space2>>, String> {
    let mut geometry = LevelGeometry::new();
    match &collider.shape {
        Shape::Polygon { vertices } if vertices.len() > LEVEL_ENTRIES => {
            geometry.add_polygons(std::slice::from_ref(vertices), scale.thin)
        }
        Shape::Segments { points } if points.len() > LEVEL_ENTRIES => geometry.add_segments(points),
        _ => return Ok(Some(collider)),
    }
    let (centre, rotation) = (collider.centre, collider.rotation);
    let place = [centre.x, centre.y, rotation[0], rotation[1]].map(f64::to_bits);
    let keeping = levels.keeping(source, keeping, place);
    let moving = keeping == Keeping::Moving;
    let region = if moving {
        (DVec2::NEG_INFINITY, DVec2::INFINITY)
    } else {
        region_in(centre, rotation, scale.reach)
    };
    let entries = collider.shape.table_entries();
    let key = (
        entries.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>(),
        (!moving).then_some(place),
    );
    levels.keep((source, keeping), scale, key, (centre, rotation), region, || {
        Ok(geometry.clone())
    })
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
