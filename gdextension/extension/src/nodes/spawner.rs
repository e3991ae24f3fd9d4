//! Where particles start, as resources: rectangles in 2D, boxes in 3D, filled on a grid. Their
//! properties are generated from `sph_core`'s spawner table ([`super::generated`]).

use godot::meta::Element;
use godot::prelude::*;
use sph_core::params::{WATER_SPACING_2D, WATER_SPACING_3D};
use sph_core::{Region, Space, Space2, Space3, SpawnData, SpawnerParams, MAX_SPAWN_COUNT};

use super::convert::GodotVector;
use super::generated::{ParticleSpawner2D, ParticleSpawner3D};

/// A region of the dimension as Godot stores it (a `Rect2` or an `Aabb`).
trait GodotRegion<S: Space> {
    /// The region in the core's types, its size made positive.
    fn to_region(self) -> Region<S>;
}

impl GodotRegion<Space2> for Rect2 {
    fn to_region(self) -> Region<Space2> {
        let r = self.abs();
        Region {
            min: r.position.to_core(),
            max: r.end().to_core(),
        }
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
}

/// The regions of a spawner's `regions` array.
fn regions<S: Space, R: GodotRegion<S> + Element>(array: &Array<R>) -> Vec<Region<S>> {
    array.iter_shared().map(GodotRegion::to_region).collect()
}

/// The particles `settings` spawns in `regions` at `default_spacing` (the presets'), the
/// settings' problems printed as warnings, or an error naming `class` and nothing, at once,
/// when it asks for more than a spawner allows (a tiny spacing over a large region).
fn spawn_data<S: Space>(
    settings: SpawnerParams<S>,
    regions: Vec<Region<S>>,
    default_spacing: f64,
    class: &str,
) -> SpawnData<S> {
    let (settings, issues) = settings.validated();
    for issue in issues {
        godot_warn!("{class}.{issue}");
    }
    let spec = settings.spec(regions, default_spacing);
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
fn spawn_dictionary<S, V, P>(data: &SpawnData<S>) -> VarDictionary
where
    S: Space,
    V: GodotVector<Core = S::Vector>,
    P: FromIterator<V> + ToGodot,
{
    let packed = |vs: &[S::Vector]| vs.iter().map(|&v| V::from_core(v)).collect::<P>().to_variant();
    vdict! { "positions" => &packed(&data.positions), "velocities" => &packed(&data.velocities) }
}

#[godot_api(secondary)]
impl ParticleSpawner2D {
    /// The spawn data: `{ "positions": PackedVector2Array, "velocities": PackedVector2Array }`.
    /// With spacing and particle_count both 0 it spawns at the presets' 6.4 px (a node uses its
    /// parameters' particle_spacing). A spawner that asks for more than 4194304 particles (a
    /// tiny spacing over a large region) gets an error and empty arrays, at once.
    #[func]
    fn get_spawn_data(&self) -> VarDictionary {
        let (settings, regions) = self.spawn_settings();
        let data = spawn_data(settings, regions, WATER_SPACING_2D, "ParticleSpawner2D");
        spawn_dictionary::<_, Vector2, PackedVector2Array>(&data)
    }
}

impl ParticleSpawner2D {
    /// The settings and regions as the core takes them, not yet validated.
    pub fn spawn_settings(&self) -> (SpawnerParams<Space2>, Vec<Region<Space2>>) {
        (self.to_core(), regions(&self.regions))
    }
}

#[godot_api(secondary)]
impl ParticleSpawner3D {
    /// The spawn data: `{ "positions": PackedVector3Array, "velocities": PackedVector3Array }`.
    /// With spacing and particle_count both 0 it spawns at the presets' 0.025 m. A spawner that
    /// asks for more than 4194304 particles gets an error and empty arrays, at once.
    #[func]
    fn get_spawn_data(&self) -> VarDictionary {
        let (settings, regions) = self.spawn_settings();
        let data = spawn_data(settings, regions, WATER_SPACING_3D, "ParticleSpawner3D");
        spawn_dictionary::<_, Vector3, PackedVector3Array>(&data)
    }
}

impl ParticleSpawner3D {
    /// The settings and regions as the core takes them, not yet validated.
    pub fn spawn_settings(&self) -> (SpawnerParams<Space3>, Vec<Region<Space3>>) {
        (self.to_core(), regions(&self.regions))
    }
}
