//! Where particles start, as resources: rectangles in 2D, boxes in 3D, filled on a grid.

use godot::prelude::*;
use sph_core::params::{WATER_SPACING_2D, WATER_SPACING_3D};
use sph_core::{Amount, Region, Space, Space2, Space3, SpawnData, SpawnSpec, MAX_SPAWN_COUNT};

use super::validate::Validator;

/// Where and how particles start: one or more rectangles filled
/// on a grid, with an initial velocity and a random jitter. The same `random_seed` always gives
/// the same particles.
#[derive(GodotClass)]
#[class(tool, base = Resource)]
pub struct ParticleSpawner2D {
    /// Rectangles to fill, in the simulation node's local coordinates (px).
    #[export]
    regions: Array<Rect2>,
    /// Total number of particles, shared between the regions by area (0 to 4194304). Used when
    /// `spacing` is 0; with both 0, the particles are spawned at the parameters'
    /// `particle_spacing`.
    #[export(range = (0.0, 4194304.0, 1.0))]
    particle_count: i32,
    /// Grid spacing (px, 0 to 1000); when above 0 it decides the count instead of
    /// `particle_count`. Leave it and `particle_count` at 0 to spawn at the spacing that the
    /// parameters' rest density assumes (`FluidParameters2D.particle_spacing`).
    #[export(range = (0.0, 1000.0, 0.01, suffix = "px"))]
    spacing: f64,
    /// Velocity every particle starts with (px/s).
    #[export]
    initial_velocity: Vector2,
    /// Largest random offset from the grid point per axis (px, 0 to 1000).
    #[export(range = (0.0, 1000.0, 0.01, suffix = "px"))]
    jitter: f64,
    /// Seed of the jitter; the same seed reproduces the same particles.
    #[export]
    random_seed: i64,
    base: Base<Resource>,
}

#[godot_api]
impl IResource for ParticleSpawner2D {
    fn init(base: Base<Resource>) -> Self {
        ParticleSpawner2D {
            regions: array![Rect2::new(Vector2::new(20.0, 20.0), Vector2::new(260.0, 460.0))],
            particle_count: 3000,
            spacing: WATER_SPACING_2D,
            initial_velocity: Vector2::ZERO,
            jitter: 0.5,
            random_seed: 1,
            base,
        }
    }
}

#[godot_api]
impl ParticleSpawner2D {
    /// The spawn data: `{ "positions": PackedVector2Array, "velocities": PackedVector2Array }`.
    /// With spacing and particle_count both 0 it spawns at the water preset's 6.4 px (a node
    /// uses its parameters' particle_spacing). A spawner that asks for more than 4194304
    /// particles (a tiny spacing over a large region) gets an error and empty arrays, at once.
    #[func]
    fn get_spawn_data(&self) -> VarDictionary {
        let data = checked_spawn(|v| self.spec(v, WATER_SPACING_2D), "ParticleSpawner2D").unwrap_or_default();
        let v2 = |v: &glam::DVec2| Vector2::new(v.x as f32, v.y as f32);
        let positions: PackedVector2Array = data.positions.iter().map(v2).collect();
        let velocities: PackedVector2Array = data.velocities.iter().map(v2).collect();
        vdict! { "positions" => &positions, "velocities" => &velocities }
    }
}

impl ParticleSpawner2D {
    /// The spawn description for `sph_core`, with out-of-range values clamped; with spacing and
    /// particle_count both 0, a grid at `default_spacing` (the parameters' particle_spacing).
    pub fn spec(&self, v: &mut Validator, default_spacing: f64) -> SpawnSpec<Space2> {
        let regions = self
            .regions
            .iter_shared()
            .map(|r| {
                let r = r.abs();
                Region {
                    min: glam::DVec2::new(r.position.x as f64, r.position.y as f64),
                    max: glam::DVec2::new(r.end().x as f64, r.end().y as f64),
                }
            })
            .collect();
        let velocity = v.check_vector("initial_velocity", self.initial_velocity, Vector2::ZERO);
        let velocity = glam::DVec2::new(velocity.x as f64, velocity.y as f64);
        let settings = (self.spacing, self.particle_count, self.jitter, self.random_seed);
        spec_from(regions, velocity, settings, default_spacing, v)
    }
}

/// A spawn description from the values both spawners share: (spacing, particle_count, jitter,
/// random_seed), validated; with spacing and particle_count both 0, a grid at
/// `default_spacing`.
fn spec_from<S: Space>(
    regions: Vec<Region<S>>,
    initial_velocity: S::Vector,
    (spacing, particle_count, jitter, seed): (f64, i32, f64, i64),
    default_spacing: f64,
    v: &mut Validator,
) -> SpawnSpec<S> {
    let spacing = v.check("spacing", spacing, 0.0);
    let count = v.check("particle_count", particle_count as f64, 0.0) as u32;
    let amount = if spacing > 0.0 {
        Amount::Spacing(spacing)
    } else if count > 0 {
        Amount::Count(count)
    } else {
        Amount::Spacing(default_spacing)
    };
    SpawnSpec {
        regions,
        amount,
        initial_velocity,
        jitter: v.check("jitter", jitter, 0.0),
        seed: seed as u64,
    }
}

/// The particles of the spec that `spec` validates (its messages printed as warnings), or an
/// error naming `class` and nothing, at once, when it asks for more than a spawner allows (a tiny
/// spacing over a large region).
fn checked_spawn<S: Space>(
    spec: impl FnOnce(&mut Validator) -> SpawnSpec<S>,
    class: &'static str,
) -> Option<SpawnData<S>> {
    let mut validator = Validator::new(class);
    let spec = spec(&mut validator);
    for m in validator.messages {
        godot_warn!("{m}");
    }
    let requested = spec.count();
    if requested > MAX_SPAWN_COUNT {
        godot_error!(
            "{class}.get_spawn_data: the spawner asks for {requested} particles, more than the \
             {MAX_SPAWN_COUNT} a spawner allows: nothing spawned (raise spacing or lower particle_count)"
        );
        return None;
    }
    Some(spec.spawn())
}

/// Where and how particles start in 3D: one or more boxes filled on a grid, with an initial
/// velocity and a random jitter. The same `random_seed` always gives the same particles.
#[derive(GodotClass)]
#[class(tool, base = Resource)]
pub struct ParticleSpawner3D {
    /// Boxes to fill, in the simulation node's local coordinates (m).
    #[export]
    regions: Array<Aabb>,
    /// Total number of particles, shared between the regions by volume (0 to 4194304). Used
    /// when `spacing` is 0; with both 0, the particles are spawned at the parameters'
    /// `particle_spacing`.
    #[export(range = (0.0, 4194304.0, 1.0))]
    particle_count: i32,
    /// Grid spacing (m, 0 to 10); when above 0 it decides the count instead of
    /// `particle_count`. Leave it and `particle_count` at 0 to spawn at the spacing that the
    /// parameters' rest density assumes (`FluidParameters3D.particle_spacing`, 0.025 m in the
    /// presets).
    #[export(range = (0.0, 10.0, 0.0001, suffix = "m"))]
    spacing: f64,
    /// Velocity every particle starts with (m/s).
    #[export]
    initial_velocity: Vector3,
    /// Largest random offset from the grid point per axis (m, 0 to 10).
    #[export(range = (0.0, 10.0, 0.0001, suffix = "m"))]
    jitter: f64,
    /// Seed of the jitter; the same seed reproduces the same particles.
    #[export]
    random_seed: i64,
    base: Base<Resource>,
}

#[godot_api]
impl IResource for ParticleSpawner3D {
    fn init(base: Base<Resource>) -> Self {
        ParticleSpawner3D {
            regions: array![Aabb::new(Vector3::new(0.02, 0.02, 0.02), Vector3::new(0.5, 0.6, 0.56))],
            particle_count: 10000,
            spacing: WATER_SPACING_3D,
            initial_velocity: Vector3::ZERO,
            jitter: 0.1 * WATER_SPACING_3D,
            random_seed: 1,
            base,
        }
    }
}

#[godot_api]
impl ParticleSpawner3D {
    /// The spawn data: `{ "positions": PackedVector3Array, "velocities": PackedVector3Array }`.
    /// With spacing and particle_count both 0 it spawns at the presets' 0.025 m. A spawner that
    /// asks for more than 4194304 particles gets an error and empty arrays, at once.
    #[func]
    fn get_spawn_data(&self) -> VarDictionary {
        let data = checked_spawn(|v| self.spec(v, WATER_SPACING_3D), "ParticleSpawner3D").unwrap_or_default();
        let v3 = |v: &glam::DVec3| Vector3::new(v.x as f32, v.y as f32, v.z as f32);
        let positions: PackedVector3Array = data.positions.iter().map(v3).collect();
        let velocities: PackedVector3Array = data.velocities.iter().map(v3).collect();
        vdict! { "positions" => &positions, "velocities" => &velocities }
    }
}

impl ParticleSpawner3D {
    /// As [`ParticleSpawner2D::spec`], in 3D.
    pub fn spec(&self, v: &mut Validator, default_spacing: f64) -> SpawnSpec<Space3> {
        let corner = |p: Vector3| glam::DVec3::new(p.x as f64, p.y as f64, p.z as f64);
        let regions = self
            .regions
            .iter_shared()
            .map(|b| {
                let b = b.abs();
                Region {
                    min: corner(b.position),
                    max: corner(b.end()),
                }
            })
            .collect();
        let velocity = v.check_vector("initial_velocity", self.initial_velocity, Vector3::ZERO);
        let settings = (self.spacing, self.particle_count, self.jitter, self.random_seed);
        spec_from(regions, corner(velocity), settings, default_spacing, v)
    }
}
