//! Archimedes on the CPU solver: a 2D box of half the water's density, dropped onto a still pool
//! of the realtime preset and moved by the fluid's push of each frame (integrated here as a
//! rigid body would be, given the push of the frame that made it), floats half under its water
//! line and settles.

use glam::DVec2;
use sph_core::{Amount, Collider, CpuSolver, FluidParams, Region, Shape, Space2, SpawnSpec};

/// The water line away from the box at x = 200: the mean of the highest particle of each strip
/// two spacings wide more than 80 px from it, less half a spacing (the free surface lies half a
/// spacing above the centres of its top layer).
fn water_line(solver: &CpuSolver<Space2>, width: f64, s: f64) -> f64 {
    let mut tops = vec![f64::MAX; (width / (2.0 * s)) as usize + 1];
    for p in solver.positions().iter().filter(|p| (p.x - 200.0).abs() > 80.0) {
        let strip = (p.x / (2.0 * s)) as usize;
        tops[strip] = tops[strip].min(p.y);
    }
    let tops: Vec<f64> = tops.into_iter().filter(|t| *t < f64::MAX).collect();
    tops.iter().sum::<f64>() / tops.len() as f64 - 0.5 * s
}

/// Over frames 300 to 600 the box's bottom lies 0.5 +- 0.05 of its height under the water
/// line, and in the last 100 frames it moves at under 10 px/s. Without the position-based
/// solver's minimum pair distance the pool's top layer crowds and the box floats at 0.39.
#[test]
fn a_box_of_half_the_waters_density_floats_half_under() {
    let tank = DVec2::new(400.0, 300.0);
    let params = FluidParams {
        bounds_max: tank,
        ..FluidParams::<Space2>::realtime()
    };
    let s = params.particle_spacing;
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(2.0, 150.0),
            max: DVec2::new(398.0, 298.0),
        }],
        amount: Amount::Spacing(s),
        initial_velocity: DVec2::ZERO,
        jitter: 0.0,
        seed: 1,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    for _ in 0..60 {
        solver.step_frame(&params);
    }
    let size = DVec2::new(60.0, 40.0);
    // The water's mass per area: a particle per spacing squared.
    let mass = 0.5 * params.particle_mass / (s * s) * size.x * size.y;
    let (mut centre, mut velocity) = (DVec2::new(200.0, 125.0), DVec2::ZERO);
    let frame = 1.0 / 60.0;
    let (mut depths, mut late_speed) = (Vec::new(), 0.0_f64);
    for n in 0..600 {
        let mut body = Collider::<Space2>::fixed(
            Shape::Box {
                half_extents: 0.5 * size,
            },
            centre,
            [1.0, 0.0, 0.0, 0.0],
        );
        (body.body, body.linear_velocity, body.centre_of_mass) = (0, velocity, centre);
        solver.set_colliders(vec![body]);
        solver.step_frame(&params);
        let impulse = solver
            .take_body_pushes()
            .iter()
            .fold(DVec2::ZERO, |j, sum| j + sum.impulse);
        // Upright and on the tank's centre line: only its height moves.
        velocity.y += impulse.y / mass + params.gravity.y * frame;
        centre.y += velocity.y * frame;
        if n >= 300 {
            depths.push((centre.y + 0.5 * size.y - water_line(&solver, tank.x, s)) / size.y);
        }
        if n >= 500 {
            late_speed = late_speed.max(velocity.y.abs());
        }
    }
    let floated = depths.iter().sum::<f64>() / depths.len() as f64;
    println!("floats {floated:.3} of its height under; late top speed {late_speed:.2} px/s");
    assert!((floated - 0.5).abs() < 0.05, "floats {floated:.3} of its height under");
    assert!(late_speed < 10.0, "still moving at {late_speed:.2} px/s");
    assert_eq!(solver.rejected_count(), 0);
}
