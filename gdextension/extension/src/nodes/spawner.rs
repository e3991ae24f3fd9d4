//! Where particles start, as resources (`ParticleSpawner2D`: rectangles, `ParticleSpawner3D`:
//! boxes, filled on a grid): what their generated classes ([`super::generated`]) read through.

use godot::meta::Element;
use godot::prelude::*;
use sph_core::{Issue, Region, Space, Space2, Space3, SpawnData, SpawnSpec, SpawnerParams, MAX_SPAWN_COUNT};

use super::convert::GodotVector;

/// A region of the dimension as Godot stores it (a `Rect2` or an `Aabb`).
pub(crate) trait GodotRegion<S: Space> {
    /// The region in the core's types, its size made positive.
    fn to_region(self) -> Region<S>;
    /// `region` as Godot stores it.
    fn from_region(region: Region<S>) -> Self;
}

impl GodotRegion<Space2> for Rect2 {
    fn to_region(self) -> Region<Space2> {
        let r = self.abs();
        Region {
            min: r.position.to_core(),
            max: r.end().to_core(),
        }
    }

    fn from_region(region: Region<Space2>) -> Self {
        let min = Vector2::from_core(region.min);
        Rect2::new(min, Vector2::from_core(region.max) - min)
    }
}

impl GodotRegion<Space3> for Aabb {
    fn to_region(self) -> Region<Space3> {
        let b = self.abs();
        Region {
            min: b.position.to_core(),
            max: b.end().to_core(),
        }
    }

    fn from_region(region: Region<Space3>) -> Self {
        let min = Vector3::from_core(region.min);
        Aabb::new(min, Vector3::from_core(region.max) - min)
    }
}

/// The regions of a spawner's `regions` array.
pub(crate) fn regions<S: Space, R: GodotRegion<S> + Element>(array: &Array<R>) -> Vec<Region<S>> {
    array.iter_shared().map(GodotRegion::to_region).collect()
}

/// A spawner's values in the core's types.
pub struct SpawnerValues<S: Space> {
    /// The settings, not yet validated but for their counts.
    pub settings: SpawnerParams<S>,
    /// What was wrong with the counts.
    pub issues: Vec<Issue>,
    /// The regions to fill.
    pub regions: Vec<Region<S>>,
}

impl<S: Space> SpawnerValues<S> {
    /// The validated settings' spawn description (at `default_spacing` when they name no
    /// spacing or count), and every problem found.
    pub fn spec(self, default_spacing: f64) -> (SpawnSpec<S>, Vec<Issue>) {
        let (settings, more) = self.settings.validated();
        let mut issues = self.issues;
        issues.extend(more);
        (settings.spec(self.regions, default_spacing), issues)
    }
}

/// The particles `values` spawn at `default_spacing` (the presets'), their problems printed as
/// warnings, or an error naming `class` and nothing, at once, when they ask for more than a
/// spawner allows (a tiny spacing over a large region).
pub(crate) fn spawn_data<S: Space>(values: SpawnerValues<S>, default_spacing: f64, class: &str) -> SpawnData<S> {
    let (spec, issues) = values.spec(default_spacing);
    for issue in issues {
        godot_warn!("{class}.{issue}");
    }
    let requested = spec.count();
    if requested > MAX_SPAWN_COUNT {
        godot_error!(
            "{class}.get_spawn_data: the spawner asks for {requested} particles, more than the \
             {MAX_SPAWN_COUNT} a spawner allows: nothing spawned (raise spacing or lower particle_count)"
        );
        return SpawnData {
            positions: Vec::new(),
            velocities: Vec::new(),
        };
    }
    spec.spawn()
}

/// Spawn data as the dictionary `get_spawn_data` returns, in Godot's vector `V` packed as `P`.
pub(crate) fn spawn_dictionary<S, V, P>(data: &SpawnData<S>) -> VarDictionary
where
    S: Space,
    V: GodotVector<Core = S::Vector>,
    P: FromIterator<V> + ToGodot,
{
    let packed = |vs: &[S::Vector]| vs.iter().map(|&v| V::from_core(v)).collect::<P>().to_variant();
    vdict! { "positions" => &packed(&data.positions), "velocities" => &packed(&data.velocities) }
}
