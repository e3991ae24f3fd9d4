//! Runs a 2D dam break with the water preset and prints diagnostics, for
//! tuning the defaults: `cargo run --release -p sph_core --example dam_break
//! [key=value ...]` with keys `seconds width height column_w column_h`
//! (scene, px) and `h rho0 k kn mu damping dt substeps` (parameter overrides), `pbf=1` for the
//! position-based solver (the realtime preset) with `iterations relaxation`.

#[path = "support/key_values.rs"]
mod key_values;

use glam::DVec2;
use key_values::KeyValues;
use sph_core::params::WATER_SPACING_2D;
use sph_core::{Amount, CpuSolver, FluidParams, Region, Space2, SpawnSpec};

fn main() {
    let args = KeyValues::parse(&std::env::args().skip(1).collect::<Vec<_>>());
    let arg = |key: &str, default: f64| args.or(key, default);
    let (seconds, width, height) = (arg("seconds", 6.0), arg("width", 800.0), arg("height", 500.0));
    let (column_w, column_h) = (arg("column_w", 300.0), arg("column_h", 400.0));
    let water = if arg("pbf", 0.0) != 0.0 {
        FluidParams::<Space2>::realtime()
    } else {
        FluidParams::<Space2>::water()
    };
    let mut params = FluidParams {
        smoothing_radius: arg("h", water.smoothing_radius),
        target_density: arg("rho0", water.target_density),
        pressure_multiplier: arg("k", water.pressure_multiplier),
        near_pressure_multiplier: arg("kn", water.near_pressure_multiplier),
        viscosity_strength: arg("mu", water.viscosity_strength),
        collision_damping: arg("damping", water.collision_damping),
        time_step: arg("dt", water.time_step),
        substeps: arg("substeps", water.substeps as f64) as u32,
        iterations: arg("iterations", water.iterations as f64) as u32,
        relaxation: arg("relaxation", water.relaxation),
        ..water
    };
    params.bounds_max = DVec2::new(width, height);
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(0.0, height - column_h),
            max: DVec2::new(column_w, height),
        }],
        amount: Amount::Spacing(WATER_SPACING_2D),
        initial_velocity: DVec2::ZERO,
        jitter: 0.1 * WATER_SPACING_2D,
        seed: 1,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    let h = params.smoothing_radius;
    let frame = params.time_step * params.substeps as f64;
    println!(
        "{} particles, h = {h}, dt = {:.3e}, c = {:.0}",
        solver.len(),
        params.time_step,
        (params.acceleration_scale * params.pressure_multiplier * params.target_density / params.particle_mass).sqrt()
    );
    println!("t      KE          vmax    front   rho/rho0  interior  close_pairs");
    let frames = (seconds / frame).round() as usize;
    let mut t = 0.0;
    for f in 0..frames {
        solver.step_frame(&params);
        t += frame;
        if f % 6 != 5 {
            continue;
        }
        let p = solver.positions();
        assert!(p.iter().all(|q| q.is_finite()), "non-finite state at t = {t}");
        let mut ys: Vec<f64> = p.iter().map(|q| q.y).collect();
        ys.sort_by(f64::total_cmp);
        let surface = ys[ys.len() / 100];
        let interior = solver.mean_density_within(
            DVec2::new(2.0 * h, surface + 2.0 * h),
            DVec2::new(width - 2.0 * h, height - 2.0 * h),
        );
        println!(
            "{t:5.2} {:11.4e} {:7.1} {:7.1} {:8.4} {:8.4} {:6}",
            solver.kinetic_energy(params.particle_mass),
            solver.max_speed(),
            solver.front_position(),
            solver.mean_density() / params.target_density,
            interior / params.target_density,
            close_pairs(p, 0.25 * WATER_SPACING_2D),
        );
    }
}

/// Pairs closer than `r` (O(n²), fine for a few thousand particles).
fn close_pairs(p: &[DVec2], r: f64) -> usize {
    let mut count = 0;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            if p[i].distance_squared(p[j]) < r * r {
                count += 1;
            }
        }
    }
    count
}
