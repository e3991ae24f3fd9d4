use godot::prelude::*;
use sph_core::params::WATER_SPACING_2D;
use sph_core::{Amount, Region, Space2, SpawnSpec};

use super::validate::Validator;

/// The most particles a spawner makes (the top of `particle_count`'s range).
pub const MAX_SPAWN_COUNT: u64 = 4_194_304;

/// Where and how particles start (the seed's `ParticleSpawner`): one or more rectangles filled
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
    /// The spawn data (the seed's `GetSpawnData`): `{ "positions": PackedVector2Array,
    /// "velocities": PackedVector2Array }`. With spacing and particle_count both 0 it spawns at
    /// the water preset's 6.4 px (a node uses its parameters' particle_spacing). A spawner that
    /// asks for more than 4194304 particles (a tiny spacing over a large region) gets an error
    /// and empty arrays, at once.
    #[func]
    fn get_spawn_data(&self) -> VarDictionary {
        let mut validator = Validator::new("ParticleSpawner2D");
        let spec = self.spec(&mut validator, WATER_SPACING_2D);
        for m in validator.messages {
            godot_warn!("{m}");
        }
        let requested = spec.count();
        if requested > MAX_SPAWN_COUNT {
            godot_error!(
                "ParticleSpawner2D.get_spawn_data: the spawner asks for {requested} particles, more than \
                 the {MAX_SPAWN_COUNT} a spawner allows: nothing spawned (raise spacing or lower particle_count)"
            );
            let empty = PackedVector2Array::new();
            return vdict! { "positions" => &empty, "velocities" => &empty };
        }
        let data = spec.spawn();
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
        let spacing = v.check("spacing", self.spacing, 0.0);
        let count = v.check("particle_count", self.particle_count as f64, 0.0) as u32;
        let amount = if spacing > 0.0 {
            Amount::Spacing(spacing)
        } else if count > 0 {
            Amount::Count(count)
        } else {
            Amount::Spacing(default_spacing)
        };
        let velocity = v.check_vector("initial_velocity", self.initial_velocity, Vector2::ZERO);
        SpawnSpec {
            regions,
            amount,
            initial_velocity: glam::DVec2::new(velocity.x as f64, velocity.y as f64),
            jitter: v.check("jitter", self.jitter, 0.0),
            seed: self.random_seed as u64,
        }
    }
}
