//! The CPU twin's population: particles removed or added between steps leave the others as if
//! the simulation had been made without (or with) them from the start, bit for bit, for both
//! solvers and in both dimensions.

use glam::{DVec2, DVec3};
use sph_core::collider::Shape;
use sph_core::{Amount, Collider, CpuSolver, FluidParams, Region, Space, Space2, Space3, SpawnData, SpawnSpec};

/// The state's bits: positions, velocities and densities.
fn bits<S: Space>(solver: &CpuSolver<S>) -> Vec<u64> {
    let vectors = solver.positions().iter().chain(solver.velocities());
    vectors
        .flat_map(|v| (0..S::DIM).map(move |a| v[a].to_bits()))
        .chain(solver.densities().iter().map(|d| d.to_bits()))
        .collect()
}

/// Runs `steps` steps.
fn run<S: Space>(solver: &mut CpuSolver<S>, params: &FluidParams<S>, steps: usize) {
    for _ in 0..steps {
        solver.step(params, params.time_step);
    }
}

/// A ball removed after `before` steps: the survivors then step as a solver made of them does.
/// New particles added then step as a solver made with them does.
fn check<S: Space>(params: &FluidParams<S>, spawn: SpawnData<S>, ball: Collider<S>, extra: SpawnData<S>) {
    let mut solver = CpuSolver::with_capacity(spawn.clone(), spawn.positions.len() + extra.positions.len());
    run(&mut solver, params, 5);
    let inside = solver.positions().iter().filter(|&&x| ball.distance(x) < 0.0).count();
    assert!(inside > 5, "{}D: the ball holds particles", S::DIM);
    let removed = solver.remove_inside(std::slice::from_ref(&ball));
    assert_eq!(removed, vec![inside]);
    let survivors = SpawnData {
        positions: solver.positions().to_vec(),
        velocities: solver.velocities().to_vec(),
    };
    let mut fresh = CpuSolver::new(survivors);
    let added = solver.add_particles(&extra.positions, &extra.velocities);
    assert_eq!(added, extra.positions.len());
    let mut all = SpawnData {
        positions: fresh.positions().to_vec(),
        velocities: fresh.velocities().to_vec(),
    };
    all.positions.extend_from_slice(&extra.positions);
    all.velocities.extend_from_slice(&extra.velocities);
    fresh = CpuSolver::new(all);
    run(&mut solver, params, 10);
    run(&mut fresh, params, 10);
    assert!(
        bits(&solver) == bits(&fresh),
        "{}D {:?}: the state differs",
        S::DIM,
        params.solver
    );
    let counts = solver.population().counts();
    assert_eq!(counts.removed as usize, removed[0]);
    assert_eq!(counts.live() as usize, solver.len());
}

fn block<S: Space>(min: S::Vector, max: S::Vector, spacing: f64, seed: u64) -> SpawnData<S> {
    SpawnSpec {
        regions: vec![Region { min, max }],
        amount: Amount::Spacing(spacing),
        initial_velocity: S::splat(0.0),
        jitter: 0.1 * spacing,
        seed,
    }
    .spawn()
}

#[test]
fn removed_and_added_particles_leave_the_others_as_a_fresh_solver_2d() {
    for base in [FluidParams::<Space2>::water(), FluidParams::<Space2>::realtime()] {
        let params = FluidParams {
            bounds_max: DVec2::new(300.0, 200.0),
            ..base
        };
        let s = params.particle_spacing;
        let spawn = block::<Space2>(DVec2::new(0.0, 80.0), DVec2::new(150.0, 200.0), s, 3);
        let extra = block::<Space2>(DVec2::new(200.0, 20.0), DVec2::new(260.0, 40.0), s, 4);
        let ball = Collider::fixed(
            Shape::Ball { radius: 25.0 },
            DVec2::new(40.0, 170.0),
            [1.0, 0.0, 0.0, 0.0],
        );
        check(&params, spawn, ball, extra);
    }
}

#[test]
fn removed_and_added_particles_leave_the_others_as_a_fresh_solver_3d() {
    let params = FluidParams {
        bounds_max: DVec3::new(0.8, 0.6, 0.3),
        ..FluidParams::<Space3>::realtime()
    };
    let s = params.particle_spacing;
    let spawn = block::<Space3>(DVec3::ZERO, DVec3::new(0.2, 0.2, 0.2), s, 3);
    let extra = block::<Space3>(DVec3::new(0.5, 0.4, 0.1), DVec3::new(0.6, 0.45, 0.2), s, 4);
    let ball = Collider::fixed(
        Shape::Ball { radius: 0.06 },
        DVec3::new(0.07, 0.05, 0.1),
        [0.0, 0.0, 0.0, 1.0],
    );
    check(&params, spawn, ball, extra);
}

/// A dam break on a floor that reaches past the tank's right side, with open bounds: the water
/// that runs over the side leaves and is counted, what stays is within a step of the bounds;
/// with closed bounds none leaves.
#[test]
fn open_bounds_let_a_dam_break_leave_over_the_side() {
    let tank = DVec2::new(200.0, 150.0);
    let floor = Collider::fixed(
        Shape::Box {
            half_extents: DVec2::new(200.0, 10.0),
        },
        DVec2::new(150.0, tank.y + 10.0),
        [1.0, 0.0, 0.0, 0.0],
    );
    let mut left = Vec::new();
    for open in [false, true] {
        let params = FluidParams {
            bounds_max: tank,
            open_bounds: open,
            ..FluidParams::<Space2>::realtime()
        };
        let s = params.particle_spacing;
        let spawn = block::<Space2>(DVec2::new(0.0, 50.0), DVec2::new(80.0, tank.y), s, 5);
        let spawned = spawn.positions.len();
        let mut solver = CpuSolver::new(spawn);
        solver.set_colliders(vec![floor.clone()]);
        run(&mut solver, &params, (2.0 / params.time_step) as usize);
        // A particle leaves at the start of the step after the one that took it out.
        let reach = params.max_speed * params.time_step;
        let near = solver
            .positions()
            .iter()
            .all(|p| p.x >= -reach && p.x <= tank.x + reach && p.y >= -reach && p.y <= tank.y + reach);
        assert!(near, "open {open}: the particles left are within a step of the bounds");
        let counts = solver.population().counts();
        assert_eq!(counts.live() as usize, solver.len());
        assert_eq!(counts.spawned as usize, spawned);
        left.push(counts.removed as f64 / spawned as f64);
    }
    assert_eq!(left[0], 0.0, "closed bounds hold the water");
    assert!(left[1] > 0.2, "open bounds: {:.0}% left over the side", 100.0 * left[1]);
}
