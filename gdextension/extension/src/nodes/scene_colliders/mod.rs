//! The scene's physics bodies as colliders, in 2D ([`SceneColliders2D`]) and 3D
//! ([`SceneColliders3D`]): which bodies count, their shapes in the fluid node's frame each
//! frame, and the fluid's push given back to the rigid ones. What both share is here.

mod level;
mod three_d;
mod two_d;

use std::collections::{HashMap, VecDeque};

use crate::scene_tree::Discovery;

use crate::sim::driver::Warning;
use godot::classes::{Engine, Node, SceneTree};
use godot::obj::Inherits;
use godot::prelude::*;
use sph_core::{rigid_motion, BodySum, Collider, Shape, Space, MAX_COLLIDERS, MAX_COLLIDER_VERTICES};

use level::LevelGrids;
pub use level::LevelScale;
pub use three_d::{body_colliders as body_colliders_3d, placed_shape as placed_shape_3d, SceneColliders3D};
pub use two_d::{body_colliders as body_colliders_2d, placed_shape as placed_shape_2d, SceneColliders2D};

/// The share of the push held back by the cap ([`sph_core::push_share`]) that is kept for the
/// next frames, which give it as the cap allows: the pushes are noisy from frame to frame, and
/// dropping what the cap holds back would take the spikes out of the support but leave the
/// dips, so that a floating body sinks. The rest fades, so that a real spike (a body slammed
/// into the water) is spread and damped, not given later in full.
const KEPT_PUSH: f64 = 0.8;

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

    /// The body of `slot`, while it exists.
    fn body<T: GodotClass>(&self, slot: u32) -> Option<Gd<T>> {
        let id = self.by_body.iter().find(|(_, &s)| s == slot).map(|(&b, _)| b)?;
        Gd::try_from_instance_id(id).ok()
    }
}

/// What one gathering found.
#[derive(Default)]
pub struct Gathered<S: Space> {
    /// The colliders, at most `MAX_COLLIDERS` with `MAX_COLLIDER_VERTICES` table entries.
    pub colliders: Vec<Collider<S>>,
    /// Complaints (limits passed, unsupported shapes), for the node's warn-once.
    pub messages: Vec<(Warning, String)>,
    /// The level geometry's distance grids.
    pub level: LevelStats,
}

/// What the level geometry's distance grids take.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LevelStats {
    /// Grids kept.
    pub grids: usize,
    /// Bytes their values take.
    pub bytes: usize,
    /// Seconds this gathering's bakes took (0 when none was baked).
    pub bake_seconds: f64,
    /// Grid points this gathering's bakes computed (fewer than the grid's for an edit baked
    /// again where it changed).
    pub bake_points: usize,
    /// Bakes since the grids were made.
    pub bakes: u64,
}

/// The bookkeeping of a gathering, the same in both dimensions: the bodies and level geometry
/// nodes (tile layers, grid maps, CSG) in the tree, the push slots, each shape's last pose and
/// the limits.
struct Tracker<S: Space, B: GodotClass> {
    discovery: Option<Discovery<B>>,
    slots: BodySlots,
    poses: HashMap<InstanceId, (S::Vector, [f64; 4], u64)>,
    seen: Vec<InstanceId>,
    pushed: Vec<InstanceId>,
    shapes: usize,
    entries: usize,
    /// The gathering's physics frame, and the length of a physics tick (s).
    frame: u64,
    tick: f64,
    /// The physics frame the last pushes were given to the bodies in.
    pushed_at: Option<u64>,
    /// Per push slot, what the cap held back and is kept for the next frames.
    held: HashMap<u32, BodySum<S>>,
}

impl<S: Space, B: GodotClass + Inherits<Node>> Default for Tracker<S, B> {
    fn default() -> Self {
        Tracker {
            discovery: None,
            slots: BodySlots::default(),
            poses: HashMap::new(),
            seen: Vec::new(),
            pushed: Vec::new(),
            shapes: 0,
            entries: 0,
            frame: 0,
            tick: 0.0,
            pushed_at: None,
            held: HashMap::new(),
        }
    }
}

impl<S: Space, B: GodotClass + Inherits<Node>> Tracker<S, B> {
    /// Starts a gathering: the bodies of `tree` and its nodes that `is_level`, as they are now
    /// (a walk of the tree the first time, its signals since).
    fn begin(&mut self, tree: &Gd<SceneTree>, is_level: fn(&Gd<Node>) -> bool) -> (Vec<Gd<B>>, Vec<Gd<Node>>) {
        let engine = Engine::singleton();
        self.frame = engine.get_physics_frames();
        self.tick = 1.0 / engine.get_physics_ticks_per_second().max(1) as f64;
        if !self.discovery.as_ref().is_some_and(|d| d.follows(tree)) {
            self.discovery = Some(Discovery::new(tree.clone(), is_level));
        }
        self.seen.clear();
        self.pushed.clear();
        (self.shapes, self.entries) = (0, 0);
        let (mut bodies, mut levels) = self.discovery.as_ref().expect("made above").found();
        bodies.retain(|b| b.is_instance_valid());
        levels.retain(|n| n.is_instance_valid());
        (bodies, levels)
    }

    /// The push slot of a body the fluid pushes.
    fn push_slot(&mut self, body: InstanceId) -> u32 {
        self.pushed.push(body);
        self.slots.slot(body)
    }

    /// Whether one more shape of `geometry` fits the limits (counting it either way).
    fn fits(&mut self, geometry: &Shape<S>, taken: usize) -> bool {
        self.shapes += 1;
        let table = geometry.table_entries().len();
        if taken >= MAX_COLLIDERS || self.entries + table > MAX_COLLIDER_VERTICES {
            return false;
        }
        self.entries += table;
        true
    }

    /// The shape node `id`'s motion since the last frame that saw it (none the first time),
    /// remembering its pose.
    fn motion(&mut self, id: InstanceId, centre: S::Vector, rotation: [f64; 4]) -> Option<(S::Vector, glam::DVec3)> {
        self.seen.push(id);
        let frame = self.frame;
        let previous = self.poses.insert(id, (centre, rotation, frame))?;
        (previous.2 < frame).then(|| {
            rigid_motion::<S>(
                (previous.0, previous.1),
                (centre, rotation),
                (frame - previous.2) as f64 * self.tick,
            )
        })
    }

    /// The seconds of physics since pushes were last given (one tick the first time): the time
    /// the pushes that arrive now cover, a few frames late.
    fn push_interval(&mut self) -> f64 {
        let frame = Engine::singleton().get_physics_frames();
        let tick = 1.0 / Engine::singleton().get_physics_ticks_per_second().max(1) as f64;
        let ticks = self.pushed_at.map_or(1, |at| frame.saturating_sub(at).max(1));
        self.pushed_at = Some(frame);
        ticks as f64 * tick
    }

    /// `sum` with what was held back for `slot` before.
    fn with_held(&mut self, slot: u32, mut sum: BodySum<S>) -> BodySum<S> {
        if let Some(held) = self.held.remove(&slot) {
            sum.impulse += held.impulse;
            sum.angular_impulse += held.angular_impulse;
        }
        sum
    }

    /// Keeps `KEPT_PUSH` of what `slot`'s body did not take of `sum` (it took `share`).
    fn hold(&mut self, slot: u32, sum: &BodySum<S>, share: f64) {
        let rest = (1.0 - share) * KEPT_PUSH;
        if rest > 0.0 {
            let held = BodySum {
                impulse: sum.impulse * rest,
                angular_impulse: sum.angular_impulse * rest,
                ..BodySum::default()
            };
            self.held.insert(slot, held);
        }
    }

    /// Ends a gathering: forgets what was not seen, and says when shapes were left out.
    fn end(&mut self, found: &mut Gathered<S>) {
        let seen = &self.seen;
        self.poses.retain(|id, _| seen.contains(id));
        self.slots.retain(&self.pushed);
        let slots = &self.slots.by_body;
        self.held.retain(|slot, _| slots.values().any(|s| s == slot));
        if self.shapes > found.colliders.len() {
            found.messages.push((
                Warning::ColliderLimit,
                format!(
                    "{} collider shapes are in range, more than the {MAX_COLLIDERS} shapes with \
                 {MAX_COLLIDER_VERTICES} polygon vertices or hull planes in all that the fluid takes: {} \
                 shapes are ignored",
                    self.shapes,
                    self.shapes - found.colliders.len()
                ),
            ));
        }
    }
}

/// What a level node (a tile layer, grid map or CSG shape, not a body) gave: nothing when it
/// joined the still field, a collider of its own grid when it moves (added when in `reach`
/// and within the limits, with the velocity of its motion since the last gathering), or why it
/// is ignored.
fn add_level_node<S: Space, B: GodotClass + Inherits<Node>>(
    t: &mut Tracker<S, B>,
    (node, what): (&Gd<Node>, &str),
    kept: Result<Option<Collider<S>>, String>,
    reach: (S::Vector, S::Vector),
    found: &mut Gathered<S>,
) {
    match kept {
        Ok(Some(mut collider)) => {
            if in_reach(&collider, reach) && t.fits(&collider.shape, found.colliders.len()) {
                if let Some((v, w)) = t.motion(node.instance_id(), collider.centre, collider.rotation) {
                    (collider.linear_velocity, collider.angular_velocity) = (v, w);
                }
                found.colliders.push(collider);
            }
        }
        Ok(None) => {}
        Err(why) => found.messages.push((
            Warning::UnsupportedShape(node.instance_id()),
            format!("{what} '{}': {why}; ignored", node.get_name()),
        )),
    }
}

/// Puts the still level geometry's grids (one, unless it would be too large) first among
/// `found`'s colliders, ahead of the shapes the limits may leave out, or says why one cannot be
/// baked.
fn add_still_grids<S: Space, B: GodotClass + Inherits<Node>>(
    t: &mut Tracker<S, B>,
    levels: &mut LevelGrids<S>,
    scale: &LevelScale<S>,
    found: &mut Gathered<S>,
) {
    let unturned = if S::DIM == 2 {
        [1.0, 0.0, 0.0, 0.0]
    } else {
        [0.0, 0.0, 0.0, 1.0]
    };
    let mut first = Vec::new();
    for grid in levels.still_grids(scale) {
        match grid {
            Ok(grid) => {
                let field = Collider::fixed(Shape::Grid { grid }, S::splat(0.0), unturned);
                if t.fits(&field.shape, first.len()) {
                    first.push(field);
                }
            }
            Err(why) => found.messages.push((
                Warning::StillLevel,
                format!("still level geometry (tile layers, static trimeshes and the like): {why}; it is ignored"),
            )),
        }
    }
    found.colliders.splice(0..0, first);
    found.colliders.truncate(MAX_COLLIDERS);
}

/// Whether a collider's bounding sphere comes within the box `reach` (`(min, max)`).
fn in_reach<S: Space>(collider: &Collider<S>, reach: (S::Vector, S::Vector)) -> bool {
    let radius = collider.shape.bounding_radius();
    let mut outside = 0.0;
    for axis in 0..S::DIM {
        let c = collider.centre[axis];
        outside += (c - c.clamp(reach.0[axis], reach.1[axis])).powi(2);
    }
    radius.is_infinite() || outside.sqrt() <= radius
}
