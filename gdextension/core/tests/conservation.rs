//! Conservation laws on the CPU solver, for both solvers and both dimensions: in a closed tank
//! under gravity alone the mechanical energy never grows; without gravity, away from the walls,
//! the total momentum stays what it was; a settled pool sits at its rest density.

use glam::{DVec2, DVec3};
use sph_core::{Amount, CpuSolver, FluidParams, Region, Solver, Space, Space2, Space3, SpawnData, SpawnSpec};

/// Kinetic plus gravitational potential energy, `sum m (v²/2 - g.x)`.
fn mechanical_energy<S: Space>(solver: &CpuSolver<S>, params: &FluidParams<S>) -> f64 {
    let m = params.particle_mass;
    let potential: f64 = solver.positions().iter().map(|&x| -m * S::dot(params.gravity, x)).sum();
    solver.kinetic_energy(m) + potential
}

/// The potential energy of the particles above the floor gravity points to (axis 1).
fn potential_above_floor<S: Space>(solver: &CpuSolver<S>, params: &FluidParams<S>) -> f64 {
    let g = params.gravity[1];
    let floor = if g > 0.0 {
        params.bounds_max[1]
    } else {
        params.bounds_min[1]
    };
    let m = params.particle_mass;
    solver.positions().iter().map(|p| m * g * (floor - p[1])).sum()
}

/// Total momentum `sum m v`.
fn momentum<S: Space>(solver: &CpuSolver<S>, params: &FluidParams<S>) -> S::Vector {
    let sum = solver.velocities().iter().fold(S::splat(0.0), |acc, &v| acc + v);
    sum * params.particle_mass
}

/// The box spanning the tank but for `width` along x (from the left wall) and `height` along
/// y (from the floor gravity points to).
fn corner_box<S: Space>(params: &FluidParams<S>, width: f64, height: f64) -> Region<S> {
    let (mut min, mut max) = (params.bounds_min, params.bounds_max);
    max[0] = min[0] + width;
    if params.gravity[1] > 0.0 {
        min[1] = max[1] - height;
    } else {
        max[1] = min[1] + height;
    }
    Region { min, max }
}

/// A lattice at the preset's spacing filling `region`, at rest, each particle moved by up to
/// `jitter` spacings along each axis.
fn lattice<S: Space>(params: &FluidParams<S>, region: Region<S>, jitter: f64, seed: u64) -> SpawnData<S> {
    SpawnSpec {
        regions: vec![region],
        amount: Amount::Spacing(params.particle_spacing),
        initial_velocity: S::splat(0.0),
        jitter: jitter * params.particle_spacing,
        seed,
    }
    .spawn()
}

/// A dam break from a settled column: a column `width` x `height` settles for 1 s behind a
/// wall at `width`, then the wall goes and it collapses for `frames` frames in the closed tank.
/// Returns the largest rise of the mechanical energy above its value at the release, over the
/// column's potential energy above the floor then.
///
/// The column settles first because a fresh lattice is not in equilibrium: its free surface
/// and its walls are under-dense and its near pressure pushes outwards, and that stored energy
/// (a third of what the collapse releases in 3D, for the force solver) would come out as motion
/// at once.
fn energy_rise<S: Space>(params: &FluidParams<S>, width: f64, height: f64, frames: usize) -> f64 {
    let held = FluidParams {
        bounds_max: corner_box(params, width, height).max,
        ..*params
    };
    let mut solver = CpuSolver::new(lattice(params, corner_box(params, width, height), 0.0, 1));
    for _ in 0..60 {
        solver.step_frame(&held);
    }
    let start = mechanical_energy(&solver, params);
    let scale = potential_above_floor(&solver, params);
    let mut top = start;
    for _ in 0..frames {
        solver.step_frame(params);
        top = top.max(mechanical_energy(&solver, params));
    }
    assert_eq!(solver.rejected_count(), 0, "{:?}", params.solver);
    (top - start) / scale
}

/// Viscosity, the wall bounce and the position-based solver's constraint projection only take
/// energy away; what the settled column gives back is its compression (1-3% of its density,
/// `settled_columns.rs`), released as it spreads. Measured largest rises over the column's
/// potential energy: 2D 0.0029 (forces), 0.016 (position-based); 3D 0.0043, 0.0099. 0.03 holds
/// them; a step that gained energy (gravity doubled, say) gains a good part of what the
/// collapse releases, tenths of the column's potential energy.
const ENERGY_RISE: f64 = 0.03;

#[test]
fn mechanical_energy_never_grows_in_a_closed_tank() {
    let mut failures = Vec::new();
    let tank = DVec2::new(300.0, 200.0);
    for preset in [FluidParams::<Space2>::water(), FluidParams::<Space2>::realtime()] {
        let params = FluidParams {
            bounds_max: tank,
            ..preset
        };
        let rise = energy_rise(&params, 100.0, 160.0, 120);
        failures.extend(check(&format!("energy, 2D {:?}", params.solver), rise, ENERGY_RISE));
    }
    let tank = DVec3::new(0.5, 0.4, 0.2);
    for preset in [FluidParams::<Space3>::water(), FluidParams::<Space3>::realtime()] {
        let params = FluidParams {
            bounds_max: tank,
            ..preset
        };
        // The force solver's 50 substeps a frame: the first half second, the surge.
        let frames = if params.solver == Solver::Forces { 30 } else { 120 };
        let rise = energy_rise(&params, 0.15, 0.25, frames);
        failures.extend(check(&format!("energy, 3D {:?}", params.solver), rise, ENERGY_RISE));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// Two blobs, cubes of `sizes` side, `gap` apart along x in the middle of the tank, flying at
/// each other with opposite momenta (the larger at `speed`): a collision without mirror symmetry
/// (the blobs differ, and their lattices are jittered).
fn collision<S: Space>(params: &FluidParams<S>, sizes: [f64; 2], gap: f64, speed: f64) -> SpawnData<S> {
    let centre = (params.bounds_min + params.bounds_max) * 0.5;
    let blob = |size: f64, x: f64, seed: u64| {
        let mut c = centre;
        c[0] = x;
        let region = Region {
            min: c - S::splat(0.5 * size),
            max: c + S::splat(0.5 * size),
        };
        lattice(params, region, 0.1, seed)
    };
    let mut a = blob(sizes[0], centre[0] - 0.5 * (gap + sizes[0]), 3);
    let b = blob(sizes[1], centre[0] + 0.5 * (gap + sizes[1]), 4);
    let mut va = S::splat(0.0);
    va[0] = speed;
    let vb = va * (-(a.positions.len() as f64) / b.positions.len() as f64);
    a.velocities.iter_mut().for_each(|v| *v = va);
    a.positions.extend(b.positions);
    a.velocities.extend(b.velocities.iter().map(|_| vb));
    a
}

/// Runs a collision without gravity for `frames` frames, or until a particle comes within `h`
/// of a wall (where the walls would take momentum, and the position-based constraint counts
/// them). Returns the largest drift of the total momentum over its scale `sum m |v|` at the
/// start, and the frames run.
fn momentum_drift<S: Space>(params: &FluidParams<S>, spawn: SpawnData<S>, frames: usize) -> (f64, usize) {
    let scale: f64 = spawn.velocities.iter().map(|&v| S::dot(v, v).sqrt()).sum::<f64>() * params.particle_mass;
    let mut solver = CpuSolver::new(spawn);
    let start = momentum(&solver, params);
    let mut drift = 0.0f64;
    let h = params.smoothing_radius;
    for frame in 0..frames {
        solver.step_frame(params);
        let d = momentum(&solver, params) - start;
        drift = drift.max(S::dot(d, d).sqrt() / scale);
        let near_a_wall = solver
            .positions()
            .iter()
            .any(|p| (0..S::DIM).any(|a| p[a] - params.bounds_min[a] < h || params.bounds_max[a] - p[a] < h));
        if near_a_wall {
            return (drift, frame + 1);
        }
    }
    (drift, frames)
}

/// The position-based solver moves each pair by equal and opposite corrections, and its
/// viscosity exchanges velocity in pairs: the momentum holds to rounding (measured 5e-14 in 2D,
/// 1e-14 in 3D). A correction longer than its cap (0.1 h, a collision much faster than these)
/// is shortened for one particle of the pair only and breaks this.
const PBF_MOMENTUM_DRIFT: f64 = 1e-12;

/// The force solver divides each pair's shared pressure by the particle's own density, not by
/// a density the pair shares, so a pair of different densities exchanges momentum unequally
/// (by their density ratio: the jittered lattices and the impact differ by a few per cent from
/// neighbour to neighbour). Measured drifts 0.008 (2D) and 0.034 (3D) of `sum m |v|`; 0.1 holds
/// them, and a pair force of the wrong sign drifts by far more.
const FORCES_MOMENTUM_DRIFT: f64 = 0.1;

#[test]
fn momentum_is_conserved_away_from_the_walls() {
    let mut failures = Vec::new();
    for preset in [FluidParams::<Space2>::water(), FluidParams::<Space2>::realtime()] {
        let params = FluidParams {
            gravity: DVec2::ZERO,
            ..preset
        };
        let (drift, ran) = momentum_drift(&params, collision(&params, [120.0, 80.0], 40.0, 50.0), 60);
        failures.extend(check_drift("2D", &params, drift, ran == 60));
    }
    for preset in [FluidParams::<Space3>::water(), FluidParams::<Space3>::realtime()] {
        let params = FluidParams {
            gravity: DVec3::ZERO,
            ..preset
        };
        let (drift, ran) = momentum_drift(&params, collision(&params, [0.2, 0.15], 0.05, 0.2), 20);
        failures.extend(check_drift("3D", &params, drift, ran == 20));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// The drift's check against its solver's limit, and that the collision ran its course away
/// from the walls (these blobs do; one flung apart by a broken step does not).
fn check_drift<S: Space>(dim: &str, params: &FluidParams<S>, drift: f64, away: bool) -> Vec<String> {
    let limit = match params.solver {
        Solver::Forces => FORCES_MOMENTUM_DRIFT,
        Solver::PositionBased => PBF_MOMENTUM_DRIFT,
    };
    let what = format!("momentum drift, {dim} {:?}", params.solver);
    let mut failures: Vec<String> = check(&what, drift, limit).into_iter().collect();
    if !away {
        failures.push(format!("{what}: a particle came within h of a wall"));
    }
    failures
}

/// A pool spanning the tank, `depth` deep, settled for `frames` frames: the mean density of its
/// interior (2h from the walls, the floor and the surface), over the rest density.
fn settled_density<S: Space>(params: &FluidParams<S>, depth: f64, frames: usize) -> f64 {
    let width = params.bounds_max[0] - params.bounds_min[0];
    let mut solver = CpuSolver::new(lattice(params, corner_box(params, width, depth), 0.1, 2));
    for _ in 0..frames {
        solver.step_frame(params);
    }
    assert_eq!(solver.rejected_count(), 0, "{:?}", params.solver);
    let h = params.smoothing_radius;
    let (mut min, mut max) = (
        params.bounds_min + S::splat(2.0 * h),
        params.bounds_max - S::splat(2.0 * h),
    );
    // The surface 2h lower: the top of the spawn, less what the pool may have settled.
    if params.gravity[1] > 0.0 {
        min[1] = params.bounds_max[1] - depth + 2.0 * h;
    } else {
        max[1] = params.bounds_min[1] + depth - 2.0 * h;
    }
    solver.mean_density_within(min, max) / params.target_density
}

#[test]
fn settled_pools_sit_at_their_rest_density() {
    let mut failures = Vec::new();
    let tank = DVec2::new(300.0, 200.0);
    for preset in [FluidParams::<Space2>::water(), FluidParams::<Space2>::realtime()] {
        let params = FluidParams {
            bounds_max: tank,
            ..preset
        };
        let ratio = settled_density(&params, 100.0, 60);
        failures.extend(check(
            &format!("density, 2D {:?}", params.solver),
            (ratio - 1.0).abs(),
            DENSITY_BAND,
        ));
    }
    let tank = DVec3::new(0.3, 0.35, 0.25);
    for preset in [FluidParams::<Space3>::water(), FluidParams::<Space3>::realtime()] {
        let params = FluidParams {
            bounds_max: tank,
            ..preset
        };
        let frames = if params.solver == Solver::Forces { 30 } else { 60 };
        let ratio = settled_density(&params, 0.25, frames);
        failures.extend(check(
            &format!("density, 3D {:?}", params.solver),
            (ratio - 1.0).abs(),
            DENSITY_BAND,
        ));
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

/// How far a settled pool's interior density may be from rho0. The force presets settle within
/// 0.3% of it (their near pressure is a background pressure that held them 1.7% and 1.9% below
/// it at 0.1.0's, five times theirs), the position-based ones above it (a few iterations leave
/// some compression: measured 1.010 in 2D, 1.023 in 3D). A
/// pressure too soft to hold the pool up (a hundredth of the stiffness: 0.43-0.48 over) or a
/// constraint too weak (a tenth of each correction: 0.04-0.11 over) misses it.
const DENSITY_BAND: f64 = 0.03;

/// Prints `value` against its `limit`, and says what failed where it is not below it (each
/// test checks every case, then fails with the list).
fn check(what: &str, value: f64, limit: f64) -> Option<String> {
    eprintln!("{what}: {value:.3e} (limit {limit:.0e})");
    if value < limit {
        None
    } else {
        Some(format!("{what}: {value} not below {limit}"))
    }
}
