//! Level geometry as colliders: each source (a tile layer, a body's trimesh or height map, a
//! grid map, a CSG shape) baked into a distance grid in its own frame, kept while its
//! geometry stays the same (its `changed` signals are watched), and placed by its transform
//! each frame like any other shape.

use std::cell::Cell;
use std::collections::hash_map::DefaultHasher;
use std::collections::HashMap;
use std::hash::{Hash, Hasher};
use std::rc::Rc;
use std::sync::Arc;

use godot::prelude::*;
use sph_core::collider::{DistanceGrid, LevelGeometry};
use sph_core::{FluidParams, Space};

use super::LevelStats;

/// The lengths the grids are baked with, from the fluid's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelScale<S: Space> {
    /// The fluid's bounds grown by the kernel's reach and the band (fluid frame): what a
    /// still source's grid must cover.
    pub reach: (S::Vector, S::Vector),
    /// The grid's cell.
    pub cell: f64,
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
        [self.cell, self.band, self.shell, self.thin].map(f64::to_bits).hash(state);
    }

    /// The grid of `geometry` over the part of `region` it takes (grown by the band and the
    /// shell): none when nothing of it is there, an error when it cannot be baked.
    pub fn bake(
        &self,
        geometry: &LevelGeometry<S>,
        region: (S::Vector, S::Vector),
    ) -> Result<Option<DistanceGrid<S>>, String> {
        let Some((lo, hi)) = geometry.bounds() else {
            return Ok(None);
        };
        let grow = self.band + self.shell;
        let (mut from, mut to) = (region.0, region.1);
        for axis in 0..S::DIM {
            from[axis] = from[axis].max(lo[axis] - grow);
            to[axis] = to[axis].min(hi[axis] + grow);
            if from[axis] > to[axis] {
                return Ok(None);
            }
        }
        geometry.bake((from, to), self.cell, self.band, self.shell).map(Some)
    }
}

/// A source's last bake.
struct Baked<S: Space> {
    key: u64,
    grid: Result<Option<Arc<DistanceGrid<S>>>, String>,
}

/// The `changed` emissions of one watched object, counted.
struct Watch {
    object: Gd<Object>,
    callable: Callable,
    count: Rc<Cell<u64>>,
}

/// The baked grids by source, and the objects whose `changed` makes them stale.
#[derive(Default)]
pub struct LevelGrids<S: Space> {
    baked: HashMap<InstanceId, Baked<S>>,
    watches: HashMap<InstanceId, Watch>,
    seen: Vec<InstanceId>,
    /// Seconds the bakes of the last gathering took.
    pub last_bake_seconds: f64,
}

impl<S: Space> LevelGrids<S> {
    /// Starts a gathering.
    pub fn begin(&mut self) {
        self.seen.clear();
        self.last_bake_seconds = 0.0;
    }

    /// How often `object` emitted `changed` since it was first watched.
    pub fn changes(&mut self, object: Gd<Object>) -> u64 {
        let id = object.instance_id();
        self.seen.push(id);
        let watch = self.watches.entry(id).or_insert_with(|| {
            let count = Rc::new(Cell::new(0));
            let counter = count.clone();
            let callable = Callable::from_fn("sph_fluid_level_changed", move |_: &[&Variant]| {
                counter.set(counter.get() + 1)
            });
            let mut object = object.clone();
            object.connect("changed", &callable);
            Watch { object, callable, count }
        });
        watch.count.get()
    }

    /// The grid of `source`: the last one while `key` (with `scale`) is the same, else
    /// `bake()`'s.
    pub fn grid(
        &mut self,
        source: InstanceId,
        scale: &LevelScale<S>,
        key: impl Hash,
        bake: impl FnOnce() -> Result<Option<DistanceGrid<S>>, String>,
    ) -> Result<Option<Arc<DistanceGrid<S>>>, String> {
        self.seen.push(source);
        let mut state = DefaultHasher::new();
        key.hash(&mut state);
        scale.hash(&mut state);
        let key = state.finish();
        if let Some(baked) = self.baked.get(&source).filter(|b| b.key == key) {
            return baked.grid.clone();
        }
        let start = std::time::Instant::now();
        let grid = bake().map(|g| g.map(Arc::new));
        self.last_bake_seconds += start.elapsed().as_secs_f64();
        self.baked.insert(
            source,
            Baked {
                key,
                grid: grid.clone(),
            },
        );
        grid
    }

    /// Ends a gathering: forgets the sources not seen, and stops watching their objects.
    pub fn end(&mut self) {
        let seen = &self.seen;
        self.baked.retain(|id, _| seen.contains(id));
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
        let grids = self.baked.values().filter_map(|b| b.grid.as_ref().ok().and_then(Option::as_ref));
        let (grids, bytes) = grids.fold((0, 0), |(n, bytes), g| (n + 1, bytes + g.bytes()));
        LevelStats {
            grids,
            bytes,
            bake_seconds: self.last_bake_seconds,
        }
    }
}

impl<S: Space> Drop for LevelGrids<S> {
    fn drop(&mut self) {
        self.seen.clear();
        self.end();
    }
}

/// A float's bits, for keys.
pub fn bits(values: &[f32]) -> Vec<u32> {
    values.iter().map(|v| v.to_bits()).collect()
}
