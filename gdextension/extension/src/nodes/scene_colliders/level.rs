//! Level geometry as colliders. The still sources (tile layers, grid maps, CSG shapes, the
//! trimeshes, height maps and large polygons of static bodies) are placed in the fluid's frame
//! and baked together into one distance grid, which has no count limit; a source on a moving
//! body gets a grid of its own in its own frame, placed by its transform each frame like any
//! other shape. A source's geometry is kept while it stays the same (its `changed` signals are
//! watched), and a grid is baked again only near what changed.

use std::cell::Cell;
use std::collections::hash_map::DefaultHasher;
use std::collections::{HashMap, HashSet};
use std::hash::{Hash, Hasher};
use std::rc::Rc;
use std::sync::Arc;

use godot::prelude::*;
use sph_core::collider::{DistanceGrid, LevelGeometry};
use sph_core::{Collider, FluidParams, Shape, Space};

use super::LevelStats;

/// The lengths the grids are baked with, from the fluid's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelScale<S: Space> {
    /// The fluid's bounds grown by the kernel's reach and the band (fluid frame): what a
    /// still source's grid must cover.
    pub reach: (S::Vector, S::Vector),
    /// The grid's cell.
    pub cell: f64,
    /// The kernel's support radius, over which the grid's wall shares are summed.
    pub support: f64,
    /// How far from the surface the distance is exact.
    pub band: f64,
    /// Half the thickness open and thin geometry is given.
    pub shell: f64,
    /// Geometry thinner than this is a shell.
    pub thin: f64,
}

impl<S: Space> LevelScale<S> {
    /// The lengths for `params`, with cells of `cell_fraction` particle spacings.
    pub fn new(params: &FluidParams<S>, cell_fraction: f64) -> Self {
        let spacing = params.particle_spacing;
        let cell = cell_fraction * spacing;
        let band = params.smoothing_radius + 2.0 * cell;
        let grow = params.smoothing_radius + band;
        LevelScale {
            reach: (params.bounds_min - S::splat(grow), params.bounds_max + S::splat(grow)),
            cell,
            support: params.smoothing_radius,
            band,
            shell: (0.5 * spacing).max(cell),
            thin: 2.0 * cell,
        }
    }

    /// A key of these lengths, for the bake's.
    fn hash(&self, state: &mut DefaultHasher) {
        for axis in 0..S::DIM {
            self.reach.0[axis].to_bits().hash(state);
            self.reach.1[axis].to_bits().hash(state);
        }
        [self.cell, self.support, self.band, self.shell, self.thin]
            .map(f64::to_bits)
            .hash(state);
    }

    /// The part of `region` that `geometry` takes (grown by the band and the shell): what its
    /// grid covers, or `None` when nothing of it is there.
    fn area(&self, geometry: &LevelGeometry<S>, region: (S::Vector, S::Vector)) -> Option<(S::Vector, S::Vector)> {
        let (lo, hi) = geometry.bounds()?;
        let grow = self.band + self.shell;
        let (mut from, mut to) = (region.0, region.1);
        for axis in 0..S::DIM {
            from[axis] = from[axis].max(lo[axis] - grow);
            to[axis] = to[axis].min(hi[axis] + grow);
            if from[axis] > to[axis] {
                return None;
            }
        }
        Some((from, to))
    }
}

/// How a level source's grid is kept.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Keeping {
    /// In the fluid's one still field: a source that does not move and gives the water no
    /// velocity.
    Merged,
    /// A grid of its own over the fluid's reach, baked again when it moves: a still source
    /// whose grid carries a velocity (a static body's constant velocity, a conveyor).
    Still,
    /// A grid of its own of the whole shape, placed by its transform each frame: a source on a
    /// body that moves.
    Moving,
}

/// Whether two boxes are the same to the bit.
fn same_area<S: Space>(a: (S::Vector, S::Vector), b: (S::Vector, S::Vector)) -> bool {
    (0..S::DIM).all(|axis| a.0[axis].to_bits() == b.0[axis].to_bits() && a.1[axis].to_bits() == b.1[axis].to_bits())
}

/// What a grid was baked from: the geometry, the lengths and the area it covers.
struct BakedFrom<S: Space> {
    geometry: LevelGeometry<S>,
    scale: LevelScale<S>,
    area: (S::Vector, S::Vector),
}

/// A source's last bake, with what it was baked from (a bake that failed keeps none), so that
/// an edit is baked again only where it changed.
struct Baked<S: Space> {
    key: u64,
    grid: Result<Option<Arc<DistanceGrid<S>>>, String>,
    from: Option<BakedFrom<S>>,
}

/// The `changed` emissions of one watched object, counted.
struct Watch {
    object: Gd<Object>,
    callable: Callable,
    count: Rc<Cell<u64>>,
}

/// A still source's geometry in the fluid's frame (`None` when none of it is in reach), by the
/// key it was built for.
struct Placed<S: Space> {
    key: u64,
    geometry: Result<Option<Arc<LevelGeometry<S>>>, String>,
}

/// A value that takes long to read, with the gatherings left until it is read again.
struct Poll {
    value: u64,
    wait: usize,
}

/// How a still source's place has changed lately.
struct Placing {
    place: u64,
    /// Gatherings in a row it moved in.
    streak: u32,
    /// Gatherings since it last moved.
    rest: u32,
    moving: bool,
    /// Whether its whole grid was refused while it moved (it stays in the field until it rests).
    refused: bool,
}

/// Gatherings in a row a still source moves in before it counts as moving.
const MOVING_STREAK: u32 = 2;
/// Gatherings at rest after which a source that counted as moving is still again.
const RESTING: u32 = 30;

/// Items a poll reads each gathering at most: one that reads more is read every
/// `items / POLL_ITEMS` gatherings.
const POLL_ITEMS: usize = 2048;

/// The baked grids by source, the still field, and the objects whose `changed` makes them
/// stale.
#[derive(Default)]
pub struct LevelGrids<S: Space> {
    /// Still sources' grids of their own, where one field for all would be too large.
    fallback: HashMap<InstanceId, Baked<S>>,
    polls: HashMap<InstanceId, Poll>,
    placings: HashMap<InstanceId, Placing>,
    baked: HashMap<InstanceId, Baked<S>>,
    placed: HashMap<InstanceId, Placed<S>>,
    /// This gathering's still sources with geometry in reach, in order, with their keys.
    still: Vec<(InstanceId, u64)>,
    /// The still sources' field.
    field: Option<Baked<S>>,
    watches: HashMap<InstanceId, Watch>,
    seen: HashSet<InstanceId>,
    /// Seconds the bakes of the last gathering took.
    pub last_bake_seconds: f64,
    /// Grid points the bakes of the last gathering computed.
    pub last_bake_points: usize,
    /// Bakes (whole or where they changed) since these grids were made.
    pub bakes: u64,
}

impl<S: Space> LevelGrids<S> {
    /// Starts a gathering.
    pub fn begin(&mut self) {
        self.seen.clear();
        self.still.clear();
        self.last_bake_seconds = 0.0;
        self.last_bake_points = 0;
    }

    /// How often `object` emitted `changed` since it was first watched.
    pub fn changes(&mut self, object: Gd<Object>) -> u64 {
        let id = object.instance_id();
        self.seen.insert(id);
        let watch = self.watches.entry(id).or_insert_with(|| {
            let count = Rc::new(Cell::new(0));
            let counter = count.clone();
            let callable = Callable::from_fn("sph_fluid_level_changed", move |_: &[&Variant]| {
                counter.set(counter.get() + 1)
            });
            let mut object = object.clone();
            object.connect("changed", &callable);
            Watch {
                object,
                callable,
                count,
            }
        });
        watch.count.get()
    }

    /// How the source `source`, kept as `keeping` says by its body, is kept now that it is
    /// placed as `place` says: a still one that moved in `MOVING_STREAK` gatherings in a row (a
    /// static body a script moves each frame) counts as moving until it has rested `RESTING`
    /// gatherings, so that it is not baked again each frame.
    pub fn keeping(&mut self, source: InstanceId, keeping: Keeping, place: impl Hash) -> Keeping {
        if keeping == Keeping::Moving {
            return keeping;
        }
        let mut state = DefaultHasher::new();
        place.hash(&mut state);
        let place = state.finish();
        let p = self.placings.entry(source).or_insert(Placing {
            place,
            streak: 0,
            rest: RESTING,
            moving: false,
            refused: false,
        });
        if p.place != place {
            (p.place, p.streak, p.rest) = (place, p.streak + 1, 0);
            p.moving |= p.streak >= MOVING_STREAK;
        } else {
            (p.streak, p.rest) = (0, p.rest.saturating_add(1));
            p.moving &= p.rest < RESTING;
            p.refused &= p.moving;
        }
        if p.moving {
            Keeping::Moving
        } else {
            keeping
        }
    }

    /// What `read()` gives for `object` (a value and the items it read), read again only
    /// once the gatherings its last reading's items asked for have passed ([`POLL_ITEMS`] a
    /// gathering): for what Godot does not signal, such as a grid map's cells.
    pub fn polled(&mut self, object: InstanceId, read: impl FnOnce() -> (u64, usize)) -> u64 {
        self.seen.insert(object);
        if let Some(poll) = self.polls.get_mut(&object).filter(|p| p.wait > 0) {
            poll.wait -= 1;
            return poll.value;
        }
        let (value, items) = read();
        self.polls.insert(
            object,
            Poll {
                value,
                wait: items / POLL_ITEMS,
            },
        );
        value
    }

    /// The grid of `source`: the last one while `key` (with `scale`) is the same, else the
    /// bake of `build()`'s geometry over the part of `region` it takes. A new geometry over the
    /// same area with the same lengths is baked again only where it differs from the last
    /// (`LevelGeometry::changed_points`).
    pub fn grid(
        &mut self,
        source: InstanceId,
        scale: &LevelScale<S>,
        key: impl Hash,
        region: (S::Vector, S::Vector),
        build: impl FnOnce() -> Result<LevelGeometry<S>, String>,
    ) -> Result<Option<Arc<DistanceGrid<S>>>, String> {
        self.seen.insert(source);
        // Its geometry from while it was still is not needed any more.
        self.placed.remove(&source);
        let key = key_of(key, scale);
        if let Some(baked) = self.baked.get(&source).filter(|b| b.key == key) {
            return baked.grid.clone();
        }
        let start = std::time::Instant::now();
        let last = self.baked.remove(&source);
        let baked = match build() {
            Ok(geometry) => self.bake(last, key, geometry, scale, region),
            Err(e) => Baked {
                key,
                grid: Err(e),
                from: None,
            },
        };
        self.last_bake_seconds += start.elapsed().as_secs_f64();
        let grid = baked.grid.clone();
        self.baked.insert(source, baked);
        grid
    }

    /// Adds the still source `source` to this gathering's field: `build()`'s geometry (in the
    /// source's frame) turned by `rotation` and moved by `centre` into the fluid's, built again
    /// only when `key` (with `scale`) changes. Its error, if it has one.
    pub fn add_still(
        &mut self,
        source: InstanceId,
        scale: &LevelScale<S>,
        key: impl Hash,
        (centre, rotation): (S::Vector, sph_core::Rotation),
        build: impl FnOnce() -> Result<LevelGeometry<S>, String>,
    ) -> Result<(), String> {
        self.seen.insert(source);
        // A grid of its own from while it moved is not needed any more.
        self.baked.remove(&source);
        let key = key_of(key, scale);
        if self.placed.get(&source).is_none_or(|p| p.key != key) {
            let start = std::time::Instant::now();
            let geometry = build().map(|local| {
                let mut placed = LevelGeometry::new();
                placed.add_placed(&local, centre, rotation);
                scale.area(&placed, scale.reach).map(|_| Arc::new(placed))
            });
            self.last_bake_seconds += start.elapsed().as_secs_f64();
            self.placed.insert(source, Placed { key, geometry });
        }
        match &self.placed[&source].geometry {
            Ok(Some(_)) => self.still.push((source, key)),
            Ok(None) => {}
            Err(e) => return Err(e.clone()),
        }
        Ok(())
    }

    /// `source`'s geometry from `build()` (in its own frame, placed at `place` in the fluid's),
    /// kept as `keeping` says: into the still field (`Ok(None)`), or as a collider on a grid of
    /// its own over `region` of its frame (`Ok(None)` when nothing of it is there). A still
    /// source that counts as moving and whose whole grid would be refused (a large tile layer
    /// a script scrolls) stays in the field, baked again as it moves.
    pub fn keep(
        &mut self,
        (source, keeping): (InstanceId, Keeping),
        scale: &LevelScale<S>,
        key: impl Hash + Clone,
        place: (S::Vector, sph_core::Rotation),
        region: (S::Vector, S::Vector),
        build: impl Fn() -> Result<LevelGeometry<S>, String>,
    ) -> Result<Option<Collider<S>>, String> {
        let refused = self.placings.get(&source).is_some_and(|p| p.refused);
        if keeping != Keeping::Merged && !refused {
            match (
                self.grid(source, scale, key.clone(), region, &build),
                self.placings.get_mut(&source),
            ) {
                (Err(_), Some(p)) if p.moving => p.refused = true,
                (grid, _) => {
                    return grid.map(|g| g.map(|grid| Collider::fixed(Shape::Grid { grid }, place.0, place.1)))
                }
            }
        }
        let (centre, rotation) = place;
        let at: Vec<u64> = (0..S::DIM)
            .map(|axis| centre[axis].to_bits())
            .chain(rotation.map(f64::to_bits))
            .collect();
        self.add_still(source, scale, (key, at), place, build).map(|()| None)
    }

    /// The still sources' grids, in the fluid's frame: one field for them all (the last one
    /// while the same sources with the same keys are there, else baked again where they
    /// changed, when it covers the same area), or, where the field would pass
    /// `MAX_GRID_POINTS` (sparse sources across large bounds), a grid per source over its own
    /// part, as before they were merged. Empty when there is no still geometry in reach.
    pub fn still_grids(&mut self, scale: &LevelScale<S>) -> Vec<Result<Arc<DistanceGrid<S>>, String>> {
        if self.still.is_empty() {
            self.field = None;
            self.fallback.clear();
            return Vec::new();
        }
        let key = key_of(&self.still, scale);
        if self.field.as_ref().is_none_or(|f| f.key != key) {
            let start = std::time::Instant::now();
            let mut geometry = LevelGeometry::new();
            for (source, _) in &self.still {
                if let Ok(Some(placed)) = &self.placed[source].geometry {
                    geometry.add(placed);
                }
            }
            let last = self.field.take();
            let field = self.bake(last, key, geometry, scale, scale.reach);
            self.last_bake_seconds += start.elapsed().as_secs_f64();
            self.field = Some(field);
        }
        let field = self.field.as_ref().expect("baked above");
        if field.grid.is_ok() || self.still.len() == 1 {
            self.fallback.clear();
            return field.grid.clone().transpose().into_iter().collect();
        }
        let mut grids = Vec::new();
        for (source, key) in self.still.clone() {
            if self.fallback.get(&source).is_none_or(|b| b.key != key) {
                let start = std::time::Instant::now();
                let Ok(Some(placed)) = &self.placed[&source].geometry else {
                    continue;
                };
                let geometry = LevelGeometry::clone(placed);
                let last = self.fallback.remove(&source);
                let baked = self.bake(last, key, geometry, scale, scale.reach);
                self.last_bake_seconds += start.elapsed().as_secs_f64();
                self.fallback.insert(source, baked);
            }
            grids.extend(self.fallback[&source].grid.clone().transpose());
        }
        grids
    }

    /// `geometry` baked over the part of `region` it takes: where it differs from `last`'s
    /// when that covers the same area with the same lengths, else whole.
    fn bake(
        &mut self,
        last: Option<Baked<S>>,
        key: u64,
        geometry: LevelGeometry<S>,
        scale: &LevelScale<S>,
        region: (S::Vector, S::Vector),
    ) -> Baked<S> {
        let Some(area) = scale.area(&geometry, region) else {
            return Baked {
                key,
                grid: Ok(None),
                from: None,
            };
        };
        self.bakes += 1;
        let partial = last.as_ref().and_then(|b| {
            let from = b.from.as_ref()?;
            let old_grid = b.grid.as_ref().ok()?.as_ref()?;
            if from.scale != *scale || !same_area::<S>(from.area, area) {
                return None;
            }
            let window = geometry.changed_points(&from.geometry, old_grid, scale.band + scale.shell);
            self.last_bake_points += window.iter().map(|w| w.len()).product::<usize>();
            let grid = geometry.rebake(old_grid, &window, scale.band, scale.shell);
            Some(Ok(grid.with_shares(scale.support, &window)))
        });
        let grid = partial.unwrap_or_else(|| {
            let grid = geometry.bake(area, scale.cell, scale.band, scale.shell)?;
            self.last_bake_points += grid.values.len();
            let whole = grid.size.map(|n| 0..n as usize);
            Ok(grid.with_shares(scale.support, &whole))
        });
        let from = grid.is_ok().then_some(BakedFrom {
            geometry,
            scale: *scale,
            area,
        });
        Baked {
            key,
            grid: grid.map(|g| Some(Arc::new(g))),
            from,
        }
    }

    /// Ends a gathering: forgets the sources not seen, and stops watching their objects.
    pub fn end(&mut self) {
        let seen = &self.seen;
        self.baked.retain(|id, _| seen.contains(id));
        self.placed.retain(|id, _| seen.contains(id));
        self.fallback.retain(|id, _| seen.contains(id));
        self.polls.retain(|id, _| seen.contains(id));
        self.placings.retain(|id, _| seen.contains(id));
        self.watches.retain(|id, watch| {
            let keep = seen.contains(id);
            if !keep && watch.object.is_instance_valid() && watch.object.is_connected("changed", &watch.callable) {
                watch.object.disconnect("changed", &watch.callable);
            }
            keep
        });
    }

    /// The grids kept, the bytes they take, and the last gathering's bake time.
    pub fn stats(&self) -> LevelStats {
        let grids = self
            .baked
            .values()
            .chain(self.fallback.values())
            .chain(&self.field)
            .filter_map(|b| b.grid.as_ref().ok().and_then(Option::as_ref));
        let (grids, bytes) = grids.fold((0, 0), |(n, bytes), g| (n + 1, bytes + g.bytes()));
        LevelStats {
            grids,
            bytes,
            bake_seconds: self.last_bake_seconds,
            bake_points: self.last_bake_points,
            bakes: self.bakes,
        }
    }
}

impl<S: Space> Drop for LevelGrids<S> {
    fn drop(&mut self) {
        self.seen.clear();
        self.end();
    }
}

/// `key` and `scale` hashed together: what a bake is kept by.
fn key_of<S: Space>(key: impl Hash, scale: &LevelScale<S>) -> u64 {
    let mut state = DefaultHasher::new();
    key.hash(&mut state);
    scale.hash(&mut state);
    state.finish()
}

/// A float's bits, for keys.
pub fn bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|v| v.to_bits()).collect()
}
