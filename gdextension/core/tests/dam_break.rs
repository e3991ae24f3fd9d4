//! Dam breaks of the 2D water and realtime presets on the CPU solver (seconds of simulated
//! time each): the water collapses and settles near its rest density, never enters the
//! colliders, and the seed preset stays stable.

use glam::DVec2;
use sph_core::params::WATER_SPACING_2D;
use sph_core::{Amount, Collider, CpuSolver, FluidParams, Region, Shape, Solver, Space2, SpawnSpec};

/// The mean density of the interior of the fluid in `tank`, relative to rho0, minus 1: 2h
/// below the free surface (the 5th percentile of y) and 2h from the walls and the floor,
/// where a particle has a full neighbourhood.
fn interior_density_error(solver: &CpuSolver<Space2>, params: &FluidParams<Space2>, tank: DVec2) -> f64 {
    let h = params.smoothing_radius;
    let mut ys: Vec<f64> = solver.positions().iter().map(|p| p.y).collect();
    ys.sort_by(f64::total_cmp);
    let surface = ys[ys.len() / 20];
    let interior = solver.mean_density_within(
        DVec2::new(2.0 * h, surface + 2.0 * h),
        DVec2::new(tank.x - 2.0 * h, tank.y - 2.0 * h),
    );
    interior / params.target_density - 1.0
}

/// A 160 x 280 px column of water at the spacing the presets assume, against the left wall
/// and on the floor of `tank` (y grows down).
fn column_spec(tank: DVec2) -> SpawnSpec<Space2> {
    SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(0.0, tank.y - 280.0),
            max: DVec2::new(160.0, tank.y),
        }],
        amount: Amount::Spacing(WATER_SPACING_2D),
        initial_velocity: DVec2::ZERO,
        jitter: 0.1 * WATER_SPACING_2D,
        seed: 11,
    }
}

/// Mean kinetic energy over `frames` frames.
fn mean_energy(solver: &mut CpuSolver<Space2>, params: &FluidParams<Space2>, frames: usize) -> f64 {
    let mut sum = 0.0;
    for _ in 0..frames {
        solver.step_frame(params);
        sum += solver.kinetic_energy(params.particle_mass);
    }
    sum / frames as f64
}

/// The water preset in a 400 x 300 px tank: a 160 x 280 px column
/// (1075 particles) collapses, sloshes and calms down within 3 s
/// (3600 steps; a few hundred steps is only the first 0.3 s of the fall).
#[test]
fn dam_break_collapses_and_settles() {
    let tank = DVec2::new(400.0, 300.0);
    let params = FluidParams {
        bounds_max: tank,
        ..FluidParams::<Space2>::water()
    };
    let mut solver = CpuSolver::new(column_spec(tank).spawn());
    assert_eq!(solver.len(), 1075);
    let sound_speed = (params.pressure_multiplier * params.target_density).sqrt();
    let mut energies = Vec::new();
    for _ in 0..6 {
        energies.push(mean_energy(&mut solver, &params, 30));
        let inside = solver
            .positions()
            .iter()
            .all(|p| p.is_finite() && p.cmpge(params.bounds_min).all() && p.cmple(params.bounds_max).all());
        assert!(inside, "a particle left the tank or is not finite");
        assert!(
            solver.max_speed() < 0.5 * sound_speed,
            "blow-up: {}",
            solver.max_speed()
        );
    }
    // The collapse (the more energetic of the 0.5 s windows in the first
    // second) against 2.5..3 s; measured ratio 0.08..0.09 over 5 seeds.
    let (early, late) = (energies[0].max(energies[1]), energies[5]);
    assert!(late < 0.2 * early, "kinetic energy {energies:?}");
    assert!(solver.front_position() > 350.0, "the water reached the far wall");

    // Interior: 2h below the free surface (5th percentile of y) and 2h
    // from the walls and floor. Measured 1.7..1.8% under rho0 (5 seeds),
    // the near pressure's background pressure documented on the preset.
    let error = interior_density_error(&solver, &params, tank);
    assert!(error.abs() < 0.03, "interior density off by {error}");
}

/// The position-based solver at two steps per frame: a dam break stays stable (nothing
/// rejected, no kinetic energy above the column's starting potential energy, speeds far
/// below the clamp), reaches the far wall, calms down, and its interior settles near rho0.
#[test]
fn position_based_dam_break_is_stable_and_settles() {
    let tank = DVec2::new(400.0, 300.0);
    let params = FluidParams {
        bounds_max: tank,
        ..FluidParams::<Space2>::realtime()
    };
    let mut solver = CpuSolver::new(column_spec(tank).spawn());
    let m = params.particle_mass;
    let potential: f64 = solver
        .positions()
        .iter()
        .map(|p: &DVec2| m * params.gravity.y * (tank.y - p.y))
        .sum();
    let mut energies = Vec::new();
    let mut top_speed: f64 = 0.0;
    for _ in 0..12 {
        let mut sum = 0.0;
        for _ in 0..15 {
            solver.step_frame(&params);
            let ke = solver.kinetic_energy(m);
            assert!(
                ke <= potential,
                "kinetic energy {ke} above the starting potential {potential}"
            );
            top_speed = top_speed.max(solver.max_speed());
            sum += ke;
        }
        energies.push(sum / 15.0);
    }
    assert_eq!(solver.rejected_count(), 0);
    assert!(top_speed < 0.2 * params.max_speed, "top speed {top_speed}");
    let inside = solver
        .positions()
        .iter()
        .all(|p| p.is_finite() && p.cmpge(params.bounds_min).all() && p.cmple(params.bounds_max).all());
    assert!(inside, "a particle left the tank or is not finite");
    let early = energies[..4].iter().copied().fold(0.0, f64::max);
    let late = energies[11];
    assert!(late < 0.3 * early, "kinetic energy {energies:?}");
    let error = interior_density_error(&solver, &params, tank);
    assert!(error.abs() < 0.03, "interior density off by {error}");
    eprintln!("position-based dam break: energies {energies:?}, top speed {top_speed}, interior {error}");
}

/// A dam break past a circle and a turned slab, into a wall thinner than a spacing, with
/// both solvers: the water reaches every obstacle and never crosses the wall, and no
/// particle ever gets half a spacing inside one (the fluid's frame, y down).
#[test]
fn dam_break_stays_out_of_colliders() {
    let tank = DVec2::new(400.0, 200.0);
    let obstacles = vec![
        Collider::fixed(
            Shape::Ball { radius: 12.0 },
            DVec2::new(170.0, 170.0),
            [1.0, 0.0, 0.0, 0.0],
        ),
        Collider::fixed(
            Shape::Box {
                half_extents: DVec2::new(25.0, 4.0),
            },
            DVec2::new(240.0, 175.0),
            [0.866, 0.5, 0.0, 0.0],
        ),
        Collider::fixed(
            Shape::Box {
                half_extents: DVec2::new(1.0, 100.0),
            },
            DVec2::new(320.0, 100.0),
            [1.0, 0.0, 0.0, 0.0],
        ),
    ];
    // A 150 x 180 px column, seed 3, the rest as `column_spec`.
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(0.0, tank.y - 180.0),
            max: DVec2::new(150.0, tank.y),
        }],
        seed: 3,
        ..column_spec(tank)
    };
    for solver in [Solver::Forces, Solver::PositionBased] {
        let mut params = FluidParams {
            bounds_max: tank,
            solver,
            ..FluidParams::<Space2>::water()
        };
        let mut sim = CpuSolver::new(spec.spawn());
        if solver == Solver::PositionBased {
            (params.time_step, params.substeps) = (1.0 / 120.0, 2);
        }
        sim.set_colliders(obstacles.clone());
        let mut reached = [false; 3];
        let frames = 90;
        for _ in 0..frames {
            sim.step_frame(&params);
            for (k, c) in obstacles.iter().enumerate() {
                let depths: Vec<f64> = sim.positions().iter().map(|&p| c.distance(p)).collect();
                let deep = depths.iter().filter(|&&d| d < -0.5 * WATER_SPACING_2D).count();
                assert_eq!(deep, 0, "{solver:?}: {deep} particles deep inside obstacle {k}");
                reached[k] |= depths.iter().any(|&d| d < WATER_SPACING_2D);
            }
        }
        assert_eq!(reached, [true; 3], "{solver:?}: the water did not reach every obstacle");
        assert_eq!(sim.rejected_count(), 0);
        // Nothing gets past the thin wall.
        assert!(
            sim.positions().iter().all(|p| p.x < 321.0),
            "{solver:?} crossed the thin wall"
        );
    }
}

/// The seed preset (tiny acceleration scale) stays finite and in bounds.
#[test]
fn seed_preset_is_stable() {
    let params = FluidParams::<Space2>::seed();
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(0.0, 300.0),
            max: DVec2::new(200.0, 500.0),
        }],
        amount: Amount::Count(900),
        initial_velocity: DVec2::new(50.0, 0.0),
        jitter: 0.5,
        seed: 1,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    for _ in 0..10 {
        solver.step_frame(&params);
    }
    assert!(solver.positions().iter().all(|p| p.is_finite()));
    assert!(solver.max_speed() < 100.0);
}
