//! The stability limit of the explicit viscosity term. Both solvers change a particle's
//! velocity by `mu dt sum_j (v_j - v_i) W(d_ij)` (poly6), an explicit step of a diffusion
//! whose fastest mode on the rest lattice decays at `lambda_max = max_k sum_(j != i) W(r_j)
//! (1 - cos(k . r_j))` per unit of `mu`. The step multiplies that mode by `1 - mu dt
//! lambda_max`, so it grows, alternating in sign, once `mu > 2 / (dt lambda_max)`: the speed
//! clamp then hides a fluid that no longer damps. At the realtime preset's step (1/120 s, h 16
//! px, spacing 6.4 px) the limit is about 9,600 px²/s; water's 1/1200 s step allows ten times
//! as much.

use crate::kernels::Kernels;
use crate::space::Space;

/// Lattice reach (in spacings) up to which the modes are summed over the lattice's points.
const MAX_REACH: f64 = 8.0;

/// Samples per axis of the wave vectors from 0 to `pi / spacing`.
const MODES: usize = 16;

/// The largest viscosity strength (length^DIM / time) at which the explicit term damps every
/// mode of a square (cubic) lattice of `spacing` with kernels of radius `h` in steps of `dt`.
pub fn viscosity_limit<S: Space>(h: f64, spacing: f64, dt: f64) -> f64 {
    let reach = (h / spacing).ceil();
    if reach.is_nan() || reach > MAX_REACH {
        // Many neighbours: the lattice sum is the kernel's integral, 1 / spacing^DIM, and no
        // mode decays faster than twice it (Gershgorin's bound).
        return spacing.powi(S::DIM as i32) / dt;
    }
    let kernels = Kernels::<S>::new(h);
    let side = 2 * reach as usize + 1;
    let mut points: Vec<([f64; 3], f64)> = Vec::new();
    for index in 0..side.pow(S::DIM as u32) {
        let (mut rest, mut r) = (index, [0.0; 3]);
        for axis in r.iter_mut().take(S::DIM) {
            *axis = ((rest % side) as f64 - reach) * spacing;
            rest /= side;
        }
        let d = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
        if d > 0.0 && d < h {
            points.push((r, kernels.poly6(d)));
        }
    }
    let mut lambda_max: f64 = 0.0;
    // The lattice is symmetric under swapping axes: sample wave vectors with ordered components.
    for index in 0..(MODES + 1).pow(S::DIM as u32) {
        let (mut rest, mut k) = (index, [0usize; 3]);
        for axis in k.iter_mut().take(S::DIM) {
            *axis = rest % (MODES + 1);
            rest /= MODES + 1;
        }
        if k.windows(2).take(S::DIM - 1).any(|w| w[0] > w[1]) {
            continue;
        }
        let scale = std::f64::consts::PI / (spacing * MODES as f64);
        let lambda: f64 = points
            .iter()
            .map(|(r, w)| {
                let phase: f64 = (0..S::DIM).map(|a| k[a] as f64 * scale * r[a]).sum();
                w * (1.0 - phase.cos())
            })
            .sum();
        lambda_max = lambda_max.max(lambda);
    }
    if lambda_max > 0.0 {
        2.0 / (dt * lambda_max)
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::FluidParams;
    use crate::space::{Space2, Space3};

    #[test]
    fn the_presets_limits() {
        let p = FluidParams::<Space2>::realtime();
        let limit = viscosity_limit::<Space2>(p.smoothing_radius, p.particle_spacing, p.time_step);
        assert!((limit - 9582.0).abs() < 5.0, "2D realtime: {limit}");
        let w = FluidParams::<Space2>::water();
        let water = viscosity_limit::<Space2>(w.smoothing_radius, w.particle_spacing, w.time_step);
        assert!((water / limit - 10.0).abs() < 1e-9, "ten times at a tenth of the step");
        let p3 = FluidParams::<Space3>::realtime();
        let limit3 = viscosity_limit::<Space3>(p3.smoothing_radius, p3.particle_spacing, p3.time_step);
        assert!((limit3 - 3.56e-3).abs() < 2e-5, "3D realtime: {limit3}");
        assert!(FluidParams::<Space3>::viscous().viscosity_strength < limit3);
    }
}
