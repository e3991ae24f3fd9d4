//! Settled columns of the 2D and 3D realtime presets (seconds of simulated time): with the
//! tank's walls counted as fluid at rest in the density constraint, a column keeps its height.

use glam::{DVec2, DVec3};
use sph_core::{Amount, CpuSolver, FluidParams, Region, Space, Space2, Space3, SpawnSpec};

/// Twice the mean height of the particles above the floor (`axis` 1, the floor the side
/// gravity points to): the height of a column of uniform density.
fn column_height<S: Space>(solver: &CpuSolver<S>, params: &FluidParams<S>) -> f64 {
    let height = |p: &S::Vector| {
        if params.gravity[1] > 0.0 {
            params.bounds_max[1] - p[1]
        } else {
            p[1] - params.bounds_min[1]
        }
    };
    2.0 * solver.positions().iter().map(height).sum::<f64>() / solver.len() as f64
}

/// A column of the realtime preset spanning its tank, `depth` deep, settled for 2 s: its
/// height over the spawn's (the tank's walls count as fluid at rest, so the fluid near
/// them and near the floor is not squeezed to make up for the neighbours it lacks), and the
/// share of its particles within 0.05 h of a wall (lined up on it).
fn settled_fill<S: Space>(params: &FluidParams<S>, depth: f64) -> (f64, f64) {
    let mut min = params.bounds_min;
    let mut max = params.bounds_max;
    if params.gravity[1] > 0.0 {
        min[1] = max[1] - depth;
    } else {
        max[1] = min[1] + depth;
    }
    let spec = SpawnSpec {
        regions: vec![Region { min, max }],
        amount: Amount::Spacing(params.particle_spacing),
        initial_velocity: S::splat(0.0),
        jitter: 0.0,
        seed: 1,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    let spawned = column_height(&solver, params);
    for _ in 0..120 {
        solver.step_frame(params);
    }
    assert_eq!(solver.rejected_count(), 0);
    let h = params.smoothing_radius;
    let on_walls = solver
        .positions()
        .iter()
        .filter(|p| {
            (0..S::DIM).any(|a| p[a] - params.bounds_min[a] < 0.05 * h || params.bounds_max[a] - p[a] < 0.05 * h)
        })
        .count();
    (
        column_height(&solver, params) / spawned,
        on_walls as f64 / solver.len() as f64,
    )
}

/// The realtime presets' columns, 15 (6) particles deep in 2D (3D), settle within 7% of
/// their spawn's height: measured 0.966 and 0.940 with the tank's walls in the density
/// constraint (their shares multiplied at the edges and corners), 0.779 and 0.497 without them
/// (`wall_fill` 0). Fewer particles line up on the walls: 0.5% in 2D, and in 3D 10.8% against
/// 57% with `wall_fill` 0.
#[test]
fn settled_columns_keep_their_height() {
    let flat = FluidParams {
        bounds_max: DVec2::new(160.0, 300.0),
        ..FluidParams::<Space2>::realtime()
    };
    let (fill_2d, lined_2d) = settled_fill(&flat, 96.0);
    let box_3d = FluidParams {
        bounds_max: DVec3::new(0.3, 0.5, 0.3),
        ..FluidParams::<Space3>::realtime()
    };
    let (fill_3d, lined_3d) = settled_fill(&box_3d, 0.15);
    let empty_walls = FluidParams {
        wall_fill: 0.0,
        ..box_3d
    };
    let (fill_empty, lined_empty) = settled_fill(&empty_walls, 0.15);
    eprintln!(
        "settled fill: 2D {fill_2d:.3} ({lined_2d:.3} on the walls), 3D {fill_3d:.3} ({lined_3d:.3}), \
         3D with wall_fill 0 {fill_empty:.3} ({lined_empty:.3})"
    );
    assert!(fill_2d > 0.93 && fill_3d > 0.93, "2D {fill_2d}, 3D {fill_3d}");
    assert!(fill_empty < 0.6, "wall_fill 0: {fill_empty}");
    assert!(
        lined_2d < 0.02 && lined_3d < lined_empty / 3.0,
        "on the walls: 2D {lined_2d}, 3D {lined_3d} against {lined_empty}"
    );
}
