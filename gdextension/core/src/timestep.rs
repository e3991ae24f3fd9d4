//! How a frame is cut into substeps: fixed (deterministic), or adaptive under CFL-type bounds.

use crate::params::FluidParams;
use crate::space::Space;

/// The substeps of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubstepPlan {
    /// Number of substeps.
    pub count: u32,
    /// Length of each substep (seconds).
    pub dt: f64,
    /// True when the adaptive bounds needed more than `max_substeps`: the frame then simulates
    /// `count * dt`, less than the frame time.
    pub capped: bool,
}

/// The substeps for a frame of `frame_time` seconds, given the largest speed and acceleration
/// seen in the previous frame.
///
/// Fixed mode: `substeps` of `time_step`, whatever the frame time. Adaptive mode: the fewest `n`
/// with `dt = frame_time / n` no larger than `time_step`, `cfl_number * h / max_speed` and
/// `cfl_number * sqrt(h / max_acceleration)`, and `n <= max_substeps`. A frame time that is
/// zero, negative or not finite gets no substeps.
pub fn plan_substeps<S: Space>(
    params: &FluidParams<S>,
    frame_time: f64,
    max_speed: f64,
    max_acceleration: f64,
) -> SubstepPlan {
    if !params.adaptive_substeps {
        return SubstepPlan {
            count: params.substeps,
            dt: params.time_step,
            capped: false,
        };
    }
    if !(frame_time.is_finite() && frame_time > 0.0) {
        return SubstepPlan {
            count: 0,
            dt: params.time_step,
            capped: false,
        };
    }
    let h = params.smoothing_radius;
    let c = params.cfl_number;
    let mut limit = params.time_step;
    if max_speed.is_finite() && max_speed > 0.0 {
        limit = limit.min(c * h / max_speed);
    }
    if max_acceleration.is_finite() && max_acceleration > 0.0 {
        limit = limit.min(c * (h / max_acceleration).sqrt());
    }
    let cap = params.max_substeps.max(1);
    let needed = (frame_time / limit).ceil();
    if needed > cap as f64 {
        return SubstepPlan {
            count: cap,
            dt: limit,
            capped: true,
        };
    }
    let count = (needed as u32).max(1);
    SubstepPlan {
        count,
        dt: frame_time / count as f64,
        capped: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::Space2;

    fn adaptive() -> FluidParams<Space2> {
        FluidParams {
            adaptive_substeps: true,
            ..FluidParams::<Space2>::water()
        }
    }

    #[test]
    fn fixed_mode_ignores_the_frame_time() {
        let p = FluidParams::<Space2>::water();
        for t in [0.0, 1e-6, 1.0, f64::NAN] {
            assert_eq!(
                plan_substeps(&p, t, 1e9, 1e9),
                SubstepPlan {
                    count: p.substeps,
                    dt: p.time_step,
                    capped: false
                }
            );
        }
    }

    #[test]
    fn adaptive_covers_the_frame_within_every_bound() {
        let p = adaptive();
        let frame = 1.0 / 60.0;
        for (v, a) in [(0.0, 0.0), (900.0, 2e4), (5000.0, 1e6)] {
            let plan = plan_substeps(&p, frame, v, a);
            assert!(!plan.capped);
            assert!((plan.count as f64 * plan.dt - frame).abs() < 1e-12, "covers the frame");
            assert!(plan.dt <= p.time_step * (1.0 + 1e-12));
            if v > 0.0 {
                assert!(plan.dt <= p.cfl_number * p.smoothing_radius / v * (1.0 + 1e-12));
                assert!(plan.dt <= p.cfl_number * (p.smoothing_radius / a).sqrt() * (1.0 + 1e-12));
            }
            // The fewest: one substep fewer would break a bound.
            if plan.count > 1 {
                let longer = frame / (plan.count - 1) as f64;
                let limit = [
                    p.time_step,
                    p.cfl_number * p.smoothing_radius / v.max(1e-300),
                    p.cfl_number * (p.smoothing_radius / a.max(1e-300)).sqrt(),
                ]
                .into_iter()
                .fold(f64::INFINITY, f64::min);
                assert!(longer > limit);
            }
        }
    }

    #[test]
    fn adaptive_caps_and_says_so() {
        let p = adaptive();
        let plan = plan_substeps(&p, 1.0, 1e5, 0.0);
        assert!(plan.capped);
        assert_eq!(plan.count, p.max_substeps);
        assert!(plan.dt <= p.cfl_number * p.smoothing_radius / 1e5 * (1.0 + 1e-12));
    }

    #[test]
    fn adaptive_degenerate_frame_times_take_no_step() {
        let p = adaptive();
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(plan_substeps(&p, t, 0.0, 0.0).count, 0);
        }
        assert_eq!(plan_substeps(&p, 1e-6, 0.0, 0.0).count, 1);
    }
}
