//! The first standing wave of a 2D tank 192 spacings long with water 48 deep (kd about 0.75),
//! against linear theory `w^2 = g k tanh(k d)`, for the presets whose water is meant to slosh
//! (seconds of simulated time each). The viscous preset's wave is overdamped, as honey's is;
//! the seed preset is water's in slow motion (`acceleration_scale` scales gravity and pressure
//! alike), 45 times as long to run.

#[path = "support/standing_wave.rs"]
mod standing_wave;

use sph_core::params::SolverPreset;
use sph_core::{FluidParams, Space2};
use standing_wave::{measure, Tank};

const TANK: Tank = Tank {
    length: 192,
    depth: 48,
    width: 1,
    amplitude: 0.1,
};

/// The preset's wave over `seconds` is within 5% of theory's frequency, from at least four
/// crossings of the middle (a period and a half).
fn wave_follows_theory(preset: &str, seconds: f64) {
    let params = FluidParams::<Space2>::named(preset).expect("a 2D preset");
    let wave = measure(&params, TANK, seconds);
    eprintln!(
        "{preset}: {} particles, depth {:.2} spacings, frequency {:.4}/s against {:.4}/s \
         ({:.4}), {} crossings, swings {:?} px",
        wave.particles,
        wave.depth / params.particle_spacing,
        wave.frequency,
        wave.theory,
        wave.ratio(),
        wave.crossings,
        wave.swings
    );
    assert_eq!(wave.rejected, 0, "{preset}: rejected steps");
    assert!(wave.crossings >= 4, "{preset}: {} crossings", wave.crossings);
    assert!(
        (wave.ratio() - 1.0).abs() < 0.05,
        "{preset}: the wave's frequency is {:.4} of linear theory's",
        wave.ratio()
    );
}

/// Measured 1.031 (it is 1.089 in a tank half the size: the position-based wave's excess
/// shrinks as the resolution grows).
#[test]
fn realtime_wave_follows_linear_theory() {
    wave_follows_theory("realtime", 16.0);
}

/// Water's near pressure acts as a surface tension: at five times the preset's (`kn = 3e7`,
/// its value in 0.1.0) the wave ran at 1.19 of theory in this tank, 1.50 in one half its size.
#[test]
fn water_wave_follows_linear_theory() {
    wave_follows_theory("water", 9.0);
}

#[test]
fn accurate_wave_follows_linear_theory() {
    wave_follows_theory("accurate", 9.0);
}
