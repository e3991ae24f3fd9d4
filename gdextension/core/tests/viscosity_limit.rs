//! The explicit viscosity term's stability limit (`params::stability`), measured: a lattice at
//! rest with a little velocity noise (every mode) and no other force, stepped with a viscosity
//! just under the limit, loses its kinetic energy; just over it, the fastest mode grows every
//! step.

use glam::DVec2;
use sph_core::params::stability::viscosity_limit;
use sph_core::{CpuSolver, FluidParams, Solver, Space2, SpawnData};

/// Kinetic energy after `steps` steps over the start's, for a viscosity of `fraction` times
/// the limit at the realtime preset's step, radius and spacing.
fn energy_ratio(fraction: f64, steps: usize) -> f64 {
    let mut p = FluidParams::<Space2>::realtime();
    // The force solver with no pressure and no gravity: viscosity alone changes the velocities.
    p.solver = Solver::Forces;
    (p.pressure_multiplier, p.near_pressure_multiplier, p.gravity) = (0.0, 0.0, DVec2::ZERO);
    (p.bounds_min, p.bounds_max) = (DVec2::splat(-1000.0), DVec2::splat(1000.0));
    let limit = viscosity_limit::<Space2>(p.smoothing_radius, p.particle_spacing, p.time_step);
    p.viscosity_strength = fraction * limit;
    let side = 32;
    let positions: Vec<DVec2> = (0..side * side)
        .map(|k| DVec2::new((k % side) as f64, (k / side) as f64) * p.particle_spacing)
        .collect();
    // Deterministic noise of 1e-3 px/s.
    let velocities = (0..side * side)
        .map(|k: usize| {
            let a = (k.wrapping_mul(2654435761) % 1000) as f64 / 1000.0 * std::f64::consts::TAU;
            DVec2::new(a.cos(), a.sin()) * 1e-3
        })
        .collect();
    let mut solver = CpuSolver::new(SpawnData { positions, velocities });
    let start = solver.kinetic_energy(1.0);
    for _ in 0..steps {
        solver.step(&p, p.time_step);
    }
    solver.kinetic_energy(1.0) / start
}

#[test]
fn the_viscosity_limit_separates_damping_from_growth() {
    let under = energy_ratio(0.97, 100);
    let over = energy_ratio(1.1, 100);
    println!("kinetic energy after 100 steps: {under:.3e} of the start at 0.97 x the limit, {over:.3e} at 1.1 x");
    assert!(under < 1.0, "under the limit every mode decays: {under}");
    assert!(over > 100.0, "over the limit the fastest mode grows: {over}");
}
