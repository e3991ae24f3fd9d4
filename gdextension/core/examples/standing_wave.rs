//! A tank's first standing wave against linear theory (`tests/support/standing_wave.rs`), for
//! tuning: `cargo run --release -p sph_core --example standing_wave DIM PRESET LENGTH DEPTH
//! SECONDS [key=value ...]`, the tank's length and the water's depth in spacings, keys `amp`
//! (the spawned surface's amplitude over the depth, 0.1), `width` (3D: the tank along z in
//! spacings, 6), factors on the preset's `near` pressure, `pressure` and `viscosity` and on its
//! smoothing radius `h` (the rest density kept at the same share of the lattice's), and
//! `iterations`.

#[path = "support/key_values.rs"]
mod key_values;
#[path = "../tests/support/standing_wave.rs"]
mod standing_wave;

use key_values::KeyValues;
use sph_core::params::SolverPreset;
use sph_core::{FluidParams, Space, Space2, Space3};
use standing_wave::{measure, Tank};

fn run<S: Space>(mut params: FluidParams<S>, tank: Tank, seconds: f64, args: &KeyValues) {
    params.near_pressure_multiplier *= args.or("near", 1.0);
    params.pressure_multiplier *= args.or("pressure", 1.0);
    params.viscosity_strength *= args.or("viscosity", 1.0);
    params.iterations = args.get("iterations").map_or(params.iterations, |v| v as u32);
    if let Some(v) = args.get("h") {
        let rest =
            |h: f64| sph_core::Kernels::<S>::new(h).lattice_density(params.particle_spacing, params.particle_mass);
        let fill = params.target_density / rest(params.smoothing_radius);
        params.smoothing_radius *= v;
        params.target_density = fill * rest(params.smoothing_radius);
    }
    let start = std::time::Instant::now();
    let wave = measure(&params, tank, seconds);
    let s = params.particle_spacing;
    println!(
        "{} particles, depth {:.2} spacings (spawned {}): {} crossings, frequency {:.4}/s against \
         {:.4}/s, ratio {:.4}; swings {:?} spacings; {} rejected; {:.1} s",
        wave.particles,
        wave.depth / s,
        tank.depth,
        wave.crossings,
        wave.frequency,
        wave.theory,
        wave.ratio(),
        wave.swings
            .iter()
            .map(|e| (e / s * 100.0).round() / 100.0)
            .collect::<Vec<_>>(),
        wave.rejected,
        start.elapsed().as_secs_f64()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: standing_wave DIM PRESET LENGTH DEPTH SECONDS [key=value ...]";
    let number = |i: usize| -> f64 { args.get(i).and_then(|a| a.parse().ok()).expect(usage) };
    let (dim, preset, seconds) = (number(0), args.get(1).expect(usage).as_str(), number(4));
    let rest = KeyValues::parse(&args[5..]);
    let tank = Tank {
        length: number(2) as usize,
        depth: number(3) as usize,
        width: rest.or("width", 6.0) as usize,
        amplitude: rest.or("amp", 0.1),
    };
    if dim == 2.0 {
        run(
            FluidParams::<Space2>::named(preset).expect("a 2D preset"),
            tank,
            seconds,
            &rest,
        );
    } else {
        run(
            FluidParams::<Space3>::named(preset).expect("a 3D preset"),
            tank,
            seconds,
            &rest,
        );
    }
}
