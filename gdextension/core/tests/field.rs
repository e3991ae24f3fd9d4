//! The field of a pool settled by the CPU solver: full below its surface, empty above, and the
//! surface where the particles' top layer is.

use glam::DVec2;
use sph_core::{Amount, CpuSolver, FieldGrid, FieldSums, FluidField, FluidParams, Region, Space, Space2, SpawnSpec};

/// Settles `region` in `params`' tank for `frames` frames; returns the field and the positions.
fn settled<S: Space>(params: &FluidParams<S>, region: Region<S>, frames: usize) -> (FluidField<S>, Vec<S::Vector>) {
    let spec = SpawnSpec {
        regions: vec![region],
        amount: Amount::Spacing(params.particle_spacing),
        initial_velocity: S::splat(0.0),
        jitter: 0.1 * params.particle_spacing,
        seed: 7,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    for _ in 0..frames {
        solver.step_frame(params);
    }
    let grid = FieldGrid::new(params);
    let sums = FieldSums::from_particles(&grid, solver.positions(), solver.velocities());
    (FluidField::new(grid, &sums), solver.positions().to_vec())
}

#[test]
fn a_settled_pool_2d() {
    let params = FluidParams {
        bounds_max: DVec2::new(200.0, 150.0),
        ..FluidParams::<Space2>::realtime()
    };
    let region = Region {
        min: DVec2::new(0.0, 75.0),
        max: DVec2::new(200.0, 150.0),
    };
    let (field, x) = settled(&params, region, 120);
    let top = x.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let fill = field.sample_fill(DVec2::new(100.0, 0.5 * (top + 150.0)));
    let surface = field.surface_height(DVec2::new(100.0, 0.0)).unwrap();
    let in_box = x
        .iter()
        .filter(|p| (p.x - 100.0).abs() < 32.0 && (p.y - 0.5 * (top + 150.0)).abs() < 16.0)
        .count();
    eprintln!(
        "{} particles, top {top:.1}, fill {fill:.3}, surface {surface:.1}, lattice share in a box {:.3}",
        x.len(),
        in_box as f64 * params.particle_spacing.powi(2) / (64.0 * 32.0)
    );
    assert!(fill > 0.9, "{fill}");
    let h = field.grid.cell_size[1];
    assert_eq!(field.sample_fill(DVec2::new(100.0, top - 2.0 * h)), 0.0);
    assert!(
        (surface - top).abs() < h,
        "surface {surface} against the top layer {top}"
    );
}
