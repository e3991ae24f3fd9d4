//! The position-based step's corrections on the CPU solver: they move particles apart in
//! pairs, so a compressed blob in free space keeps its momentum however hard it is squeezed.

use glam::DVec2;
use sph_core::{Amount, CpuSolver, FluidParams, Region, Space2, SpawnSpec};

/// A blob at 0.8 of the rest spacing (about 1.6 times the rest density) in the middle of a large
/// tank, with no gravity: its first steps correct every particle by the most the solver allows.
/// The sum of the velocities must stay 0 up to rounding: a cap that scaled a particle's whole
/// correction would take a share of its neighbours' pushes and not of its own, and the blob
/// would drift (jitter breaks the spawn's symmetry, which would otherwise cancel that drift).
#[test]
fn squeezed_blob_keeps_its_momentum() {
    let params = FluidParams {
        gravity: DVec2::ZERO,
        bounds_max: DVec2::new(2000.0, 2000.0),
        ..FluidParams::<Space2>::realtime()
    };
    let spacing = 0.8 * params.particle_spacing;
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(900.0, 900.0),
            max: DVec2::new(1000.0, 1000.0),
        }],
        amount: Amount::Spacing(spacing),
        initial_velocity: DVec2::ZERO,
        jitter: 0.2 * spacing,
        seed: 3,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    for _ in 0..3 {
        solver.step(&params, params.time_step);
    }
    let v = solver.velocities();
    let momentum = v.iter().copied().sum::<DVec2>().length();
    let moved = v.iter().map(|v| v.length()).sum::<f64>();
    eprintln!(
        "{} particles: |sum v| = {momentum:.3e}, sum |v| = {moved:.3e} px/s",
        v.len()
    );
    assert!(moved > 1e3, "the blob expands: sum |v| = {moved}");
    assert!(
        momentum < 1e-9 * moved,
        "|sum v| = {momentum} against sum |v| = {moved}"
    );
}
