//! What a collider does to a particle at the edge of what it can handle, for both solvers: a
//! particle at the very centre of a ball (where the distance has no gradient) leaves it upwards,
//! and a body faster than the speed limit cannot fling a particle past it (the speed clamp comes
//! after the collider's response).

use glam::{DVec2, DVec3};
use sph_core::{Collider, CpuSolver, FluidParams, Shape, Solver, Space, Space2, Space3, SpawnData};

const SOLVERS: [Solver; 2] = [Solver::Forces, Solver::PositionBased];

/// One particle at rest at the centre of a ball of radius `r` with no gravity, after one step:
/// its position relative to the centre.
fn out_of_the_centre<S: Space>(mut p: FluidParams<S>, centre: S::Vector, r: f64) -> S::Vector {
    p.gravity = S::splat(0.0);
    let mut sim = CpuSolver::new(SpawnData {
        positions: vec![centre],
        velocities: vec![S::splat(0.0)],
    });
    sim.set_colliders(vec![Collider::fixed(
        Shape::Ball { radius: r },
        centre,
        [1.0, 0.0, 0.0, 0.0],
    )]);
    sim.step(&p, p.time_step);
    sim.positions()[0] - centre
}

#[test]
fn a_particle_at_a_balls_centre_leaves_it_upwards() {
    for solver in SOLVERS {
        let p2 = FluidParams::<Space2> {
            solver,
            ..FluidParams::<Space2>::water()
        };
        let r2 = 10.0;
        let moved = out_of_the_centre(p2, DVec2::new(400.0, 250.0), r2);
        // 2D: y grows down, so up is -y.
        assert!(moved.y < -r2 && moved.x.abs() < 1e-9, "2D {solver:?}: {moved}");
        let p3 = FluidParams::<Space3> {
            solver,
            ..FluidParams::<Space3>::realtime()
        };
        let r3 = 0.05;
        let moved = out_of_the_centre(p3, DVec3::new(0.8, 0.5, 0.3), r3);
        assert!(
            moved.y > r3 && moved.x.abs() < 1e-9 && moved.z.abs() < 1e-9,
            "3D {solver:?}: {moved}"
        );
    }
}

/// A box rising at three times max_speed with a particle on its top: after a step the particle
/// moves no faster than max_speed, whichever solver.
#[test]
fn a_fast_body_cannot_fling_a_particle_past_the_speed_limit() {
    for solver in SOLVERS {
        let mut p = FluidParams::<Space2> {
            solver,
            ..FluidParams::<Space2>::water()
        };
        p.max_speed = 100.0;
        p.gravity = DVec2::ZERO;
        let top = 300.0;
        let mut body = Collider::fixed(
            Shape::Box {
                half_extents: DVec2::new(50.0, 10.0),
            },
            DVec2::new(400.0, top + 10.0),
            [1.0, 0.0, 0.0, 0.0],
        );
        // Rising: y grows down.
        body.linear_velocity = DVec2::new(0.0, -3.0 * p.max_speed);
        let mut sim = CpuSolver::new(SpawnData {
            positions: vec![DVec2::new(400.0, top - 0.05)],
            velocities: vec![DVec2::ZERO],
        });
        sim.set_colliders(vec![body]);
        sim.step(&p, p.time_step);
        let v = sim.velocities()[0];
        assert!(v.y < 0.0, "{solver:?}: the body pushed it up: {v}");
        assert!(
            v.length() <= p.max_speed * (1.0 + 1e-12),
            "{solver:?}: {} px/s",
            v.length()
        );
    }
}
