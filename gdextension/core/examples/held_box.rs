//! The fluid's push on a box held still at a depth in a settled 2D pool of the realtime preset,
//! against Archimedes' (the weight of the water its submerged part displaces, at the pool's own
//! number density below its surface), over 4 s after 2 s of settling around it: `cargo run
//! --release -p sph_core --example held_box DEPTH_SHARE [WIDTH HEIGHT [ITERATIONS]]`, the box's
//! bottom `DEPTH_SHARE` of its height under the water line (the mean of the top particle of each
//! column away from the box, less half a spacing), its size in px (60 x 40), the constraint
//! iterations per step (the preset's 2).

use glam::DVec2;
use sph_core::{Amount, Collider, CpuSolver, FluidParams, Region, Shape, Space2, SpawnSpec};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let share: f64 = args.first().and_then(|a| a.parse().ok()).expect("DEPTH_SHARE");
    let tank = DVec2::new(400.0, 300.0);
    let params = FluidParams {
        bounds_max: tank,
        iterations: args.get(3).and_then(|a| a.parse().ok()).unwrap_or(2),
        ..FluidParams::<Space2>::realtime()
    };
    let spec = SpawnSpec {
        regions: vec![Region {
            min: DVec2::new(2.0, 150.0),
            max: DVec2::new(398.0, 298.0),
        }],
        amount: Amount::Spacing(params.particle_spacing),
        initial_velocity: DVec2::ZERO,
        jitter: 0.0,
        seed: 1,
    };
    let mut solver = CpuSolver::new(spec.spawn());
    for _ in 0..120 {
        solver.step_frame(&params);
    }
    let s = params.particle_spacing;
    let line = |solver: &CpuSolver<Space2>| {
        let mut tops = vec![f64::MAX; (tank.x / s) as usize + 1];
        for p in solver.positions() {
            if (p.x - 200.0).abs() > 80.0 {
                let c = (p.x / s) as usize;
                tops[c] = tops[c].min(p.y);
            }
        }
        let tops: Vec<f64> = tops.into_iter().filter(|t| *t < f64::MAX).collect();
        tops.iter().sum::<f64>() / tops.len() as f64 - 0.5 * s
    };
    let length = |i: usize, default: f64| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(default);
    let size = DVec2::new(length(1, 60.0), length(2, 40.0));
    let water = line(&solver);
    let centre = DVec2::new(200.0, water + share * size.y - 0.5 * size.y);
    let mut body = Collider::<Space2>::fixed(
        Shape::Box {
            half_extents: 0.5 * size,
        },
        centre,
        [1.0, 0.0, 0.0, 0.0],
    );
    body.body = 0;
    solver.remove_inside(&[body.clone()]);
    solver.set_colliders(vec![body]);
    for _ in 0..120 {
        solver.step_frame(&params);
    }
    solver.take_body_pushes();
    let frames = 240;
    let mut impulse = DVec2::ZERO;
    for _ in 0..frames {
        solver.step_frame(&params);
        for sum in solver.take_body_pushes() {
            impulse += sum.impulse;
        }
    }
    let seconds = frames as f64 / 60.0;
    let force = impulse / seconds;
    let water = line(&solver);
    let bottom = centre.y + 0.5 * size.y;
    let submerged = ((bottom - water).clamp(0.0, size.y)) * size.x;
    // The pool's number density below the surface, away from the box.
    let band = solver
        .positions()
        .iter()
        .filter(|p| (p.x - 200.0).abs() > 80.0 && p.y > water + 2.0 * s && p.y < water + 8.0 * s)
        .count() as f64
        / ((tank.x - 160.0) * 6.0 * s);
    let archimedes = band * params.particle_mass * params.gravity.y * submerged;
    println!(
        "bottom {:.2} under the line at {water:.2} ({:.3} of the height): upward force {:.1}, \
         Archimedes {archimedes:.1} (number density {:.4} per s^2), ratio {:.3}; sideways {:.1}",
        bottom - water,
        (bottom - water) / size.y,
        -force.y,
        band * s * s,
        -force.y / archimedes,
        force.x
    );
}
