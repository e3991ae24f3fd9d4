//! What gameplay asks the water, on both fluid nodes: the fill, velocity, submersion and surface
//! height at a point, and how far a body is under water, from the coarse field of
//! `sph_core::field`. Every query is in the node's parent's coordinates (the frame the bodies
//! beside the node live in) and reads only the latest field on the CPU, so none stalls: on the
//! GPU the field is read back asynchronously and is two or three frames old. The field is built
//! only while something asks: a query keeps it on for [`FIELD_KEEP_MS`].

use std::cell::Cell;
use std::rc::Rc;

use godot::classes::{PhysicsBody2D, PhysicsBody3D, Time};
use godot::prelude::*;
use sph_core::{FluidField, Space, Space2, Space3, Submersion};

use super::convert::GodotVector;
use super::core::NodeCore;
use super::generated::{FluidSimulation2D, FluidSimulation3D};
use super::scene_colliders::{body_colliders_2d, body_colliders_3d};
use crate::sim::Dimension;

/// How long the field is still built after the last query (ms).
pub const FIELD_KEEP_MS: u64 = 1000;

/// Points a side of the lattice that samples a body's shape for its submersion: 256 per shape
/// in 2D, 512 in 3D.
const SHAPE_SAMPLES: [usize; 2] = [16, 8];

/// When the field was last asked for.
#[derive(Default)]
pub struct FieldDemand {
    asked_ms: Cell<Option<u64>>,
}

impl FieldDemand {
    /// Notes a query now.
    pub fn ask(&self) {
        self.asked_ms.set(Some(Time::singleton().get_ticks_msec()));
    }

    /// Whether a query came in the last [`FIELD_KEEP_MS`].
    pub fn wanted(&self) -> bool {
        let now = Time::singleton().get_ticks_msec();
        self.asked_ms
            .get()
            .is_some_and(|at| now.saturating_sub(at) <= FIELD_KEEP_MS)
    }
}

/// The latest field of `core`, asked for (so that it is built from the next frame on).
fn field<S: Dimension>(core: &NodeCore<S>) -> Option<Rc<FluidField<S>>> {
    core.field_demand.ask();
    core.driver.backend()?.field()
}

/// A node's place in its parent: points and directions between the parent's frame and the
/// node's (the simulation's).
pub trait ParentFrame<S: Space> {
    /// A point of the parent's frame in the node's.
    fn to_local(&self, p: S::Vector) -> S::Vector;
    /// A point of the node's frame in the parent's.
    fn to_parent(&self, p: S::Vector) -> S::Vector;
    /// A direction of the node's frame in the parent's.
    fn direction_to_parent(&self, v: S::Vector) -> S::Vector;
    /// Parent volume (area in 2D) per node volume.
    fn volume_scale(&self) -> f64;
}

impl ParentFrame<Space2> for Transform2D {
    fn to_local(&self, p: glam::DVec2) -> glam::DVec2 {
        (self.affine_inverse() * Vector2::from_core(p)).to_core()
    }
    fn to_parent(&self, p: glam::DVec2) -> glam::DVec2 {
        (*self * Vector2::from_core(p)).to_core()
    }
    fn direction_to_parent(&self, v: glam::DVec2) -> glam::DVec2 {
        self.basis_xform(Vector2::from_core(v)).to_core()
    }
    fn volume_scale(&self) -> f64 {
        self.determinant().abs() as f64
    }
}

impl ParentFrame<Space3> for Transform3D {
    fn to_local(&self, p: glam::DVec3) -> glam::DVec3 {
        (self.affine_inverse() * Vector3::from_core(p)).to_core()
    }
    fn to_parent(&self, p: glam::DVec3) -> glam::DVec3 {
        (*self * Vector3::from_core(p)).to_core()
    }
    fn direction_to_parent(&self, v: glam::DVec3) -> glam::DVec3 {
        (self.basis * Vector3::from_core(v)).to_core()
    }
    fn volume_scale(&self) -> f64 {
        self.basis.determinant().abs() as f64
    }
}

/// The queries over the dimension, in the parent's frame `frame`.
pub struct Queries<'a, S: Dimension, F: ParentFrame<S>> {
    core: &'a NodeCore<S>,
    frame: F,
}

impl<S: Dimension, F: ParentFrame<S>> Queries<'_, S, F> {
    /// The fill at parent point `p` (0 without a field or outside the bounds).
    pub fn fill(&self, p: S::Vector) -> f64 {
        field(self.core).map_or(0.0, |f| f.sample_fill(self.frame.to_local(p)))
    }

    /// The water's velocity at parent point `p`, in the parent's frame.
    pub fn velocity(&self, p: S::Vector) -> S::Vector {
        let local = field(self.core).map_or(S::splat(0.0), |f| f.sample_velocity(self.frame.to_local(p)));
        self.frame.direction_to_parent(local)
    }

    /// Whether parent point `p` is under water.
    pub fn submerged(&self, p: S::Vector) -> bool {
        field(self.core).is_some_and(|f| f.is_submerged(self.frame.to_local(p)))
    }

    /// The parent y of the water's top in the column through parent point `p` (its y
    /// ignored): the bounds' bottom where there is no water, 0 outside the bounds and without a
    /// field. Exact for a node that is moved and scaled; a rotated node's columns stay its own.
    pub fn surface(&self, p: S::Vector) -> f64 {
        let mut local = self.frame.to_local(p);
        let Some(f) = field(self.core) else {
            return 0.0;
        };
        match f.surface_height(local) {
            Some(y) => {
                local[1] = y;
                self.frame.to_parent(local)[1]
            }
            None => 0.0,
        }
    }

    /// How far `colliders` (in the node's frame) are under water, with the volumes in the
    /// parent's units and the velocity in its frame.
    pub fn submersion(&self, colliders: &[sph_core::Collider<S>]) -> Option<Submersion<S>> {
        let f = field(self.core)?;
        let mut s = f.submersion(colliders, SHAPE_SAMPLES[S::DIM - 2]);
        let scale = self.frame.volume_scale();
        s.volume *= scale;
        s.submerged_volume *= scale;
        s.velocity = self.frame.direction_to_parent(s.velocity);
        Some(s)
    }
}

impl FluidSimulation2D {
    /// The queries in the parent's frame.
    pub(crate) fn queries(&self) -> Queries<'_, Space2, Transform2D> {
        Queries {
            core: &self.core,
            frame: self.base().get_transform(),
        }
    }

    /// How far `body`'s shapes are under water (see [`Queries::submersion`]).
    pub(crate) fn body_submersion(&self, body: &Gd<PhysicsBody2D>) -> Option<Submersion<Space2>> {
        let colliders = body_colliders_2d(&self.to_gd().upcast(), body);
        self.queries().submersion(&colliders)
    }
}

impl FluidSimulation3D {
    /// The queries in the parent's frame.
    pub(crate) fn queries(&self) -> Queries<'_, Space3, Transform3D> {
        Queries {
            core: &self.core,
            frame: self.base().get_transform(),
        }
    }

    /// How far `body`'s shapes are under water (see [`Queries::submersion`]).
    pub(crate) fn body_submersion(&self, body: &Gd<PhysicsBody3D>) -> Option<Submersion<Space3>> {
        let colliders = body_colliders_3d(&self.to_gd().upcast(), body);
        self.queries().submersion(&colliders)
    }
}

#[godot_api(secondary)]
impl FluidSimulation2D {
    /// The fraction of the water there is at `point` (parent coordinates), 0 to 1: the field's
    /// cells (about one smoothing radius) interpolated between their centres. On the GPU the
    /// field is two or three frames old and is built from the first query on (0 until it
    /// arrives, and again once no query came for a second). 0 outside the bounds.
    #[func]
    fn sample_fill(&self, point: Vector2) -> f64 {
        self.queries().fill(point.to_core())
    }

    /// The water's mean velocity at `point` (parent coordinates, px/s), interpolated between
    /// the cells' means weighted by their fill; as old as `sample_fill`'s field. Zero outside
    /// the bounds and where there is no water.
    #[func]
    fn sample_velocity(&self, point: Vector2) -> Vector2 {
        Vector2::from_core(self.queries().velocity(point.to_core()))
    }

    /// Whether `point` (parent coordinates) is under water: `sample_fill(point) >= 0.5`.
    #[func]
    fn is_submerged(&self, point: Vector2) -> bool {
        self.queries().submerged(point.to_core())
    }

    /// The y (parent coordinates) of the water's top in the column at `x`: the top of the
    /// highest cell at least half full, read to within a cell's fill, interpolated between
    /// columns (one smoothing radius wide); as old as `sample_fill`'s field. The bottom of the
    /// bounds where there is no water; 0 outside them and before the first field arrives.
    #[func]
    fn get_surface_height(&self, x: f64) -> f64 {
        self.queries().surface(glam::DVec2::new(x, 0.0))
    }

    /// The share of `body`'s collision shapes (CollisionShape2D and CollisionPolygon2D) under
    /// water, 0 to 1: each shape sampled at 16 x 16 points against the field (cell resolution,
    /// as old as `sample_fill`'s field). 0 for a body outside the bounds or without shapes.
    #[func]
    fn get_submerged_fraction(&self, body: Gd<PhysicsBody2D>) -> f64 {
        self.body_submersion(&body).map_or(0.0, |s| s.fraction())
    }

    /// Whether a field has arrived and is being kept up to date (a query in the last second).
    #[func]
    fn is_field_ready(&self) -> bool {
        field(&self.core).is_some()
    }
}

#[godot_api(secondary)]
impl FluidSimulation3D {
    /// The fraction of the water there is at `point` (parent coordinates), 0 to 1: the field's
    /// cells (about one smoothing radius) interpolated between their centres. On the GPU the
    /// field is two or three frames old and is built from the first query on (0 until it
    /// arrives, and again once no query came for a second). 0 outside the bounds.
    #[func]
    fn sample_fill(&self, point: Vector3) -> f64 {
        self.queries().fill(point.to_core())
    }

    /// The water's mean velocity at `point` (parent coordinates, m/s), interpolated between
    /// the cells' means weighted by their fill; as old as `sample_fill`'s field. Zero outside
    /// the bounds and where there is no water.
    #[func]
    fn sample_velocity(&self, point: Vector3) -> Vector3 {
        Vector3::from_core(self.queries().velocity(point.to_core()))
    }

    /// Whether `point` (parent coordinates) is under water: `sample_fill(point) >= 0.5`.
    #[func]
    fn is_submerged(&self, point: Vector3) -> bool {
        self.queries().submerged(point.to_core())
    }

    /// The y (parent coordinates) of the water's top in the column at `(x, z)`: the top of the
    /// highest cell at least half full, read to within a cell's fill, interpolated between
    /// columns (one smoothing radius wide); as old as `sample_fill`'s field. The bottom of the
    /// bounds where there is no water; 0 outside them and before the first field arrives.
    #[func]
    fn get_surface_height(&self, x: f64, z: f64) -> f64 {
        self.queries().surface(glam::DVec3::new(x, 0.0, z))
    }

    /// The share of `body`'s CollisionShape3D children under water, 0 to 1: each shape sampled
    /// at 8 x 8 x 8 points against the field (cell resolution, as old as `sample_fill`'s
    /// field). Convex polygons and world boundaries count as no volume. 0 for a body outside
    /// the bounds or without shapes.
    #[func]
    fn get_submerged_fraction(&self, body: Gd<PhysicsBody3D>) -> f64 {
        self.body_submersion(&body).map_or(0.0, |s| s.fraction())
    }

    /// Whether a field has arrived and is being kept up to date (a query in the last second).
    #[func]
    fn is_field_ready(&self) -> bool {
        field(&self.core).is_some()
    }
}
