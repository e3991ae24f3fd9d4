//! A still pool of a preset: `depth` layers spawned at rest on the lattice over the tank's
//! width, and the height of its top layer over the incompressible height (the layers' height at
//! the spacing whose lattice has the rest density) as it settles; at the end, how many particles
//! the lowest spacing above the floor holds against a lattice layer's. `cargo run --release -p
//! sph_core --example still_pool DIM PRESET DEPTH WIDTH SECONDS [key=value ...]` with `DIM` 2 or
//! 3, `PRESET` a preset's name (`realtime`, `water`, `accurate`, ...), `WIDTH` the tank's
//! (px in 2D, m in 3D, both horizontal axes in 3D) and keys `iterations relaxation substeps`
//! (a 60 Hz frame split into that many steps), `error` (the `max_density_error`), `rest` (a
//! factor on the rest density) and `every` (frames between printed lines). It prints the
//! iterations the steps ran from 1 s on.

#[path = "support/key_values.rs"]
mod key_values;

use key_values::KeyValues;
use sph_core::params::SolverPreset;
use sph_core::{Amount, CpuSolver, FluidParams, Kernels, Region, Space, Space2, Space3, SpawnSpec};

fn run<S: Space>(mut params: FluidParams<S>, depth: usize, width: f64, seconds: f64, args: &KeyValues) {
    if let Some(v) = args.get("relaxation") {
        params.relaxation = v;
    }
    if let Some(v) = args.get("rest") {
        params.target_density *= v;
    }
    if let Some(v) = args.get("error") {
        params.max_density_error = v;
    }
    if let Some(v) = args.get("iterations") {
        params.iterations = v as u32;
    }
    if let Some(v) = args.get("substeps") {
        params.substeps = v as u32;
        params.time_step = 1.0 / 60.0 / v;
    }
    let every = args.or("every", 15.0).max(1.0) as usize;
    let s = params.particle_spacing;
    let height = depth as f64 * s;
    // The floor is the side gravity points to (2D: y down).
    let down = params.gravity[1] > 0.0;
    params.bounds_min = S::splat(0.0);
    params.bounds_max = S::splat(width);
    params.bounds_max[1] = (1.5 * height).max(height + 20.0 * s);
    let (mut min, mut max) = (params.bounds_min, params.bounds_max);
    if down {
        min[1] = max[1] - height;
    } else {
        max[1] = min[1] + height;
    }
    let spec = SpawnSpec {
        regions: vec![Region { min, max }],
        amount: Amount::Spacing(s),
        initial_velocity: S::splat(0.0),
        jitter: 0.0,
        seed: 1,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    let up = |p: &S::Vector| {
        if down {
            params.bounds_max[1] - p[1]
        } else {
            p[1] - params.bounds_min[1]
        }
    };
    let top = solver.positions().iter().map(up).fold(0.0, f64::max);
    let layer: Vec<usize> = (0..solver.len())
        .filter(|&i| up(&solver.positions()[i]) > top - 0.25 * s)
        .collect();
    // The lattice's height at the spacing whose lattice density is the rest density.
    let lattice = Kernels::<S>::new(params.smoothing_radius).lattice_density(s, params.particle_mass);
    let incompressible = height * (lattice / params.target_density).powf(1.0 / S::DIM as f64);
    println!(
        "{} particles, {} in the top layer; incompressible height {:.4} spacings",
        solver.len(),
        layer.len(),
        incompressible / s
    );
    let frame = params.time_step * params.substeps as f64;
    let frames = (seconds / frame).round() as usize;
    let (mut low, mut high) = (f64::MAX, f64::MIN);
    let (mut steps, mut iterations, mut most) = (0u64, 0u64, 0u32);
    let start = std::time::Instant::now();
    for f in 1..=frames {
        let t = f as f64 * frame;
        for _ in 0..params.substeps {
            solver.step(&params, params.time_step);
            if t >= 1.0 - 1e-9 {
                steps += 1;
                iterations += u64::from(solver.last_iterations());
                most = most.max(solver.last_iterations());
            }
        }
        // The top layer's centres lie half a spacing below the surface.
        let mean = layer.iter().map(|&i| up(&solver.positions()[i])).sum::<f64>() / layer.len() as f64;
        let ratio = (mean + 0.5 * s) / incompressible;
        if t >= 1.0 - 1e-9 {
            low = low.min(ratio);
            high = high.max(ratio);
        }
        if f % every == 0 {
            let n = solver.len() as f64;
            let speed = (solver.velocities().iter().map(|v| S::dot(*v, *v)).sum::<f64>() / n).sqrt();
            println!("t {t:5.2} height {ratio:.4} rms speed {speed:.3}");
        }
    }
    let floor_layer = solver.positions().iter().filter(|p| up(p) < s).count();
    println!(
        "the lowest spacing holds {floor_layer} particles, a lattice layer {}",
        layer.len()
    );
    println!(
        "from 1 s: {low:.4}..{high:.4} (peak to peak {:.4}); iterations per step {:.2} (most {most}); \
         rejected {}; {:.1} s",
        high - low,
        iterations as f64 / steps.max(1) as f64,
        solver.rejected_count(),
        start.elapsed().as_secs_f64()
    );
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: still_pool DIM PRESET DEPTH WIDTH SECONDS [key=value ...]";
    let number = |i: usize| -> f64 { args.get(i).and_then(|a| a.parse().ok()).expect(usage) };
    let (dim, preset) = (number(0), args.get(1).expect(usage).as_str());
    let (depth, width, seconds) = (number(2) as usize, number(3), number(4));
    let rest = KeyValues::parse(&args[5..]);
    if dim == 2.0 {
        let params = FluidParams::<Space2>::named(preset).expect("a 2D preset");
        run(params, depth, width, seconds, &rest);
    } else {
        let params = FluidParams::<Space3>::named(preset).expect("a 3D preset");
        run(params, depth, width, seconds, &rest);
    }
}
