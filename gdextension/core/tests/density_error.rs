//! The position-based step under a `max_density_error`: its iterations stop once the mean
//! compression is within it, so a deep pool gets the iterations it needs and a shallow one
//! fewer, and a deep pool holds its height where two fixed iterations let it sink and bounce.

use glam::DVec2;
use sph_core::{Amount, CpuSolver, FluidParams, Region, Space2, SpawnSpec};

/// A still pool of the 2D realtime preset, `depth` layers spawned at rest on the lattice over a
/// 400 px wide tank.
fn pool(depth: usize, params: &mut FluidParams<Space2>) -> CpuSolver<Space2> {
    let s = params.particle_spacing;
    let height = depth as f64 * s;
    params.bounds_max = DVec2::new(400.0, height + 20.0 * s);
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(0.0, params.bounds_max.y - height),
            max: params.bounds_max,
        }],
        amount: Amount::Spacing(s),
        initial_velocity: DVec2::ZERO,
        jitter: 0.0,
        seed: 1,
    };
    CpuSolver::new(spec.spawn())
}

/// The mean compression `max(rho / rho0 - 1, 0)` of the last constraint pass.
fn mean_compression(solver: &CpuSolver<Space2>, params: &FluidParams<Space2>) -> f64 {
    let rho0 = params.target_density;
    let sum: f64 = solver.densities().iter().map(|&rho| (rho / rho0 - 1.0).max(0.0)).sum();
    sum / solver.len() as f64
}

/// Height of the pool's top over its spawned height, from the mean of the highest tenth of the
/// particles (half a spacing above their centres).
fn height_ratio(solver: &CpuSolver<Space2>, params: &FluidParams<Space2>, depth: usize) -> f64 {
    let mut ups: Vec<f64> = solver.positions().iter().map(|p| params.bounds_max.y - p.y).collect();
    ups.sort_by(|a, b| b.total_cmp(a));
    let top = &ups[..(ups.len() / depth).max(1)];
    let s = params.particle_spacing;
    (top.iter().sum::<f64>() / top.len() as f64 + 0.5 * s) / (depth as f64 * s)
}

/// Runs `seconds` and returns, from 1 s on, the mean and the most iterations per step and the
/// lowest and highest height ratio; asserts on the way that every step that stopped early did
/// so within the error, and that no particle left the tank.
fn settle(depth: usize, params: &FluidParams<Space2>, seconds: f64) -> (f64, u32, f64, f64) {
    let mut params = *params;
    let mut solver = pool(depth, &mut params);
    let steps = (seconds / params.time_step).round() as usize;
    let (mut ran, mut counted, mut most) = (0u64, 0u64, 0u32);
    let (mut low, mut high) = (f64::MAX, f64::MIN);
    for step in 1..=steps {
        solver.step(&params, params.time_step);
        let iterations = solver.last_iterations();
        assert!(iterations <= params.iterations);
        if params.max_density_error > 0.0 && iterations < params.iterations {
            let error = mean_compression(&solver, &params);
            assert!(
                error <= params.max_density_error,
                "step {step} stopped after {iterations} iterations at a mean compression of {error}"
            );
        }
        // A step that stopped before correcting anything still keeps its particles inside.
        let outside = solver
            .positions()
            .iter()
            .filter(|p| p.cmplt(params.bounds_min).any() || p.cmpgt(params.bounds_max).any())
            .count();
        assert_eq!(outside, 0, "step {step}: particles outside the tank");
        if step as f64 * params.time_step >= 1.0 {
            ran += u64::from(iterations);
            counted += 1;
            most = most.max(iterations);
            let h = height_ratio(&solver, &params, depth);
            (low, high) = (low.min(h), high.max(h));
        }
    }
    assert_eq!(solver.rejected_count(), 0);
    (ran as f64 / counted as f64, most, low, high)
}

#[test]
fn the_density_error_sets_the_iterations_and_holds_a_deep_pool() {
    let controlled = FluidParams {
        iterations: 40,
        max_density_error: 0.01,
        ..FluidParams::<Space2>::realtime()
    };
    let (shallow, shallow_most, ..) = settle(8, &controlled, 1.5);
    let (deep, deep_most, low, high) = settle(64, &controlled, 2.0);
    let (_, fixed_most, fixed_low, fixed_high) = settle(64, &FluidParams::<Space2>::realtime(), 2.0);
    eprintln!(
        "8 deep: {shallow:.2} iterations per step (most {shallow_most}); 64 deep: {deep:.2} (most \
         {deep_most}), height {low:.4}..{high:.4}; 2 fixed iterations: {fixed_low:.4}..{fixed_high:.4}"
    );
    assert_eq!(fixed_most, 2);
    // The compression a step leaves grows with the depth: the deep pool needs more iterations.
    assert!(deep_most < controlled.iterations, "the deep pool ran into the cap");
    assert!(
        deep > 3.0 * shallow,
        "{deep} iterations per step deep, {shallow} shallow"
    );
    // The controlled deep pool stands higher than the fixed one and does not bounce.
    assert!(low > fixed_low + 0.01, "{low} against {fixed_low} with 2 iterations");
    assert!(high - low < 0.01, "the pool moves {:.4} peak to peak", high - low);
}
