//! SPH smoothing kernels with support radius `h`.
//!
//! Every kernel is a function of the distance `d` between two particles, zero
//! for `d >= h`, and normalised so that it integrates to 1 over its support in
//! the dimension of the [`Space`] (the constants live on the `Space` impls):
//!
//! | kernel | 2D | 3D |
//! |---|---|---|
//! | spiky² (density) | `6 (h-d)² / (π h⁴)` | `15 (h-d)² / (2π h⁵)` |
//! | spiky³ (near density) | `10 (h-d)³ / (π h⁵)` | `15 (h-d)³ / (π h⁶)` |
//! | poly6 (viscosity) | `4 (h²-d²)³ / (π h⁸)` | `315 (h²-d²)³ / (64π h⁹)` |

use std::marker::PhantomData;

use crate::space::Space;

/// Entries of [`wall_fraction_table`]: the wall fraction at distances `k h / (WALL_SAMPLES - 1)`.
pub const WALL_SAMPLES: usize = 33;

/// The fraction of the spiky² kernel's weight that lies beyond a plane (a line in 2D) at
/// distance `k h / (WALL_SAMPLES - 1)` from its centre, for k = 0..WALL_SAMPLES: what a solid
/// wall there would add to a particle's density, relative to a full neighbourhood, had it
/// particles (0.5 at the wall, 0 at `h`). Integrated numerically in the unit support.
pub fn wall_fraction_table<S: Space>() -> [f64; WALL_SAMPLES] {
    let steps = 4096;
    let mut table = [0.0; WALL_SAMPLES];
    for (k, entry) in table.iter_mut().enumerate() {
        let x = k as f64 / (WALL_SAMPLES - 1) as f64;
        let dr = (1.0 - x) / steps as f64;
        // Midpoint rule over r from x to 1: the kernel times the measure of the sphere (circle)
        // of radius r beyond the plane.
        *entry = (0..steps)
            .map(|i| {
                let r = x + (i as f64 + 0.5) * dr;
                let beyond = if S::DIM == 2 {
                    2.0 * r * (x / r).acos()
                } else {
                    2.0 * std::f64::consts::PI * r * (r - x)
                };
                S::SPIKY2_NORM * (1.0 - r).powi(2) * beyond * dr
            })
            .sum();
    }
    table
}

/// The wall fraction at distance `d` from the wall for support `h`, and its derivative with
/// respect to `d`: the table of [`wall_fraction_table`], linearly interpolated (as the GPU
/// does).
pub fn wall_fraction(table: &[f64; WALL_SAMPLES], d: f64, h: f64) -> (f64, f64) {
    let at = (d / h).clamp(0.0, 1.0) * (WALL_SAMPLES - 1) as f64;
    let k = (at.floor() as usize).min(WALL_SAMPLES - 2);
    let slope = table[k + 1] - table[k];
    (
        table[k] + slope * (at - k as f64),
        slope * (WALL_SAMPLES - 1) as f64 / h,
    )
}

/// Rows of [`ball_fraction_table`]: balls with `h / (radius + h) = j / (BALL_CURVATURES - 1)`.
pub const BALL_CURVATURES: usize = 17;

/// The fraction of the spiky² kernel's weight inside a ball (a disc in 2D) whose surface is at
/// distance `k h / (WALL_SAMPLES - 1)` from the kernel's centre, for the radius with
/// `h / (radius + h) = j / (BALL_CURVATURES - 1)`: entry `j * WALL_SAMPLES + k`. Row 0 (an
/// infinite radius) is the plane's [`wall_fraction_table`], the last row (a point) is 0; a ball
/// of radius `h` takes 0.44 of a neighbourhood at its surface in 2D and 0.38 in 3D, where the
/// plane takes 0.5. Integrated numerically in the unit support.
pub fn ball_fraction_table<S: Space>() -> Vec<f64> {
    let steps = 4096;
    let mut table = wall_fraction_table::<S>().to_vec();
    for j in 1..BALL_CURVATURES {
        let u = j as f64 / (BALL_CURVATURES - 1) as f64;
        let radius = (1.0 - u) / u;
        for k in 0..WALL_SAMPLES {
            let x = k as f64 / (WALL_SAMPLES - 1) as f64;
            let centre = radius + x;
            let dr = (1.0 - x) / steps as f64;
            // Midpoint rule over r from x to 1: the kernel times the measure of the sphere
            // (circle) of radius r inside the ball, whose points at angle theta from the
            // ball's centre are inside where cos(theta) > (r² + centre² - radius²) / (2 r centre).
            let sum: f64 = (0..steps)
                .map(|i| {
                    let r = x + (i as f64 + 0.5) * dr;
                    let cos = ((r * r + centre * centre - radius * radius) / (2.0 * r * centre)).clamp(-1.0, 1.0);
                    let inside = if S::DIM == 2 {
                        2.0 * r * cos.acos()
                    } else {
                        2.0 * std::f64::consts::PI * r * r * (1.0 - cos)
                    };
                    S::SPIKY2_NORM * (1.0 - r).powi(2) * inside * dr
                })
                .sum();
            table.push(if j == BALL_CURVATURES - 1 { 0.0 } else { sum });
        }
    }
    table
}

/// The ball fraction at distance `d` from the surface of a ball of `radius` for support `h`,
/// and its derivative with respect to `d`: the table of [`ball_fraction_table`], bilinearly
/// interpolated (as the GPU does).
pub fn ball_fraction(table: &[f64], d: f64, radius: f64, h: f64) -> (f64, f64) {
    let at_u = (h / (radius.max(0.0) + h)) * (BALL_CURVATURES - 1) as f64;
    let j = (at_u.floor() as usize).min(BALL_CURVATURES - 2);
    let tu = at_u - j as f64;
    let at = (d / h).clamp(0.0, 1.0) * (WALL_SAMPLES - 1) as f64;
    let k = (at.floor() as usize).min(WALL_SAMPLES - 2);
    let td = at - k as f64;
    let entry = |row: usize, col: usize| table[row * WALL_SAMPLES + col];
    let lerp = |a: f64, b: f64, t: f64| a + (b - a) * t;
    let (low, high) = (entry(j, k), entry(j + 1, k));
    let (low_next, high_next) = (entry(j, k + 1), entry(j + 1, k + 1));
    let here = lerp(low, high, tu);
    let next = lerp(low_next, high_next, tu);
    (lerp(here, next, td), (next - here) * (WALL_SAMPLES - 1) as f64 / h)
}

/// The kernels for one support radius, with the `h`-dependent scale factors
/// computed once so the per-pair evaluation is a few multiplications.
#[derive(Clone, Copy, Debug)]
pub struct Kernels<S: Space> {
    h: f64,
    spiky2_scale: f64,
    spiky3_scale: f64,
    poly6_scale: f64,
    space: PhantomData<S>,
}

impl<S: Space> Kernels<S> {
    /// Kernels with support radius `h` (must be positive).
    pub fn new(h: f64) -> Self {
        let dim = S::DIM as i32;
        Self {
            h,
            spiky2_scale: S::SPIKY2_NORM / h.powi(dim + 2),
            spiky3_scale: S::SPIKY3_NORM / h.powi(dim + 3),
            poly6_scale: S::POLY6_NORM / h.powi(dim + 6),
            space: PhantomData,
        }
    }

    /// The density (mass per length^DIM) at a particle of a square (cubic) lattice of
    /// `spacing` with particles of `mass`: the spiky² sum over the lattice points within `h`,
    /// the particle itself included. A rest density that the spawn lattice meets exactly.
    pub fn lattice_density(&self, spacing: f64, mass: f64) -> f64 {
        let reach = (self.h / spacing).ceil() as i64;
        let side = (2 * reach + 1) as usize;
        let mut sum = 0.0;
        for index in 0..side.pow(S::DIM as u32) {
            let mut rest = index;
            let mut d2 = 0.0;
            for _ in 0..S::DIM {
                let offset = (rest % side) as f64 - reach as f64;
                rest /= side;
                d2 += (offset * spacing).powi(2);
            }
            sum += self.spiky2(d2.sqrt());
        }
        mass * sum
    }

    /// The support radius.
    pub fn radius(&self) -> f64 {
        self.h
    }

    /// Spiky² kernel, used for the density.
    pub fn spiky2(&self, d: f64) -> f64 {
        if d >= self.h {
            return 0.0;
        }
        let q = self.h - d;
        self.spiky2_scale * q * q
    }

    /// d/dd of [`Self::spiky2`] (negative inside the support).
    pub fn spiky2_derivative(&self, d: f64) -> f64 {
        if d >= self.h {
            return 0.0;
        }
        -2.0 * self.spiky2_scale * (self.h - d)
    }

    /// Spiky³ kernel, used for the near density.
    pub fn spiky3(&self, d: f64) -> f64 {
        if d >= self.h {
            return 0.0;
        }
        let q = self.h - d;
        self.spiky3_scale * q * q * q
    }

    /// d/dd of [`Self::spiky3`] (negative inside the support).
    pub fn spiky3_derivative(&self, d: f64) -> f64 {
        if d >= self.h {
            return 0.0;
        }
        let q = self.h - d;
        -3.0 * self.spiky3_scale * q * q
    }

    /// Poly6 kernel, used as the viscosity weight.
    pub fn poly6(&self, d: f64) -> f64 {
        if d >= self.h {
            return 0.0;
        }
        let q = self.h * self.h - d * d;
        self.poly6_scale * q * q * q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::space::{Space2, Space3};
    use std::f64::consts::PI;

    /// The lattice sum is the documented 1.052 / s² of the 2D water preset (h = 2.5 s) and,
    /// far from the support's edge, about the continuum's 1 / s^DIM.
    #[test]
    fn lattice_density_of_the_presets() {
        let s = 6.4;
        let d2 = Kernels::<Space2>::new(2.5 * s).lattice_density(s, 1.0) * s * s;
        assert!((d2 - 1.052).abs() < 1e-3, "{d2}");
        let s = 0.025;
        let d3 = Kernels::<Space3>::new(2.0 * s).lattice_density(s, 1.0) * s * s * s;
        assert!((d3 - 1.0).abs() < 0.1, "{d3}");
        let fine = Kernels::<Space3>::new(6.0 * s).lattice_density(s, 1.0) * s * s * s;
        assert!((fine - 1.0).abs() < 0.01, "{fine}");
    }

    /// Integral of a radial function over the ball of radius `h`
    /// (composite Simpson in r; the integrands are polynomials of degree <= 8,
    /// so a few thousand intervals are far below the 1e-6 tolerance).
    fn radial_integral(dim: usize, h: f64, f: impl Fn(f64) -> f64) -> f64 {
        let n = 4000;
        let dr = h / n as f64;
        let shell = |r: f64| match dim {
            2 => 2.0 * PI * r,
            _ => 4.0 * PI * r * r,
        };
        let g = |r: f64| f(r) * shell(r);
        let mut sum = g(0.0) + g(h);
        for k in 1..n {
            let w = if k % 2 == 1 { 4.0 } else { 2.0 };
            sum += w * g(k as f64 * dr);
        }
        sum * dr / 3.0
    }

    fn check_normalised<S: Space>() {
        for h in [0.7, 1.0, 16.0] {
            let k = Kernels::<S>::new(h);
            for (name, integral) in [
                ("spiky2", radial_integral(S::DIM, h, |d| k.spiky2(d))),
                ("spiky3", radial_integral(S::DIM, h, |d| k.spiky3(d))),
                ("poly6", radial_integral(S::DIM, h, |d| k.poly6(d))),
            ] {
                assert!(
                    (integral - 1.0).abs() < 1e-6,
                    "{name} in {}D with h = {h} integrates to {integral}",
                    S::DIM
                );
            }
        }
    }

    fn check_derivatives<S: Space>() {
        let h = 2.5;
        let k = Kernels::<S>::new(h);
        let eps = 1e-6;
        for i in 1..50 {
            let d = h * i as f64 / 50.0;
            let fd2 = (k.spiky2(d + eps) - k.spiky2(d - eps)) / (2.0 * eps);
            let fd3 = (k.spiky3(d + eps) - k.spiky3(d - eps)) / (2.0 * eps);
            let scale2 = k.spiky2(0.0) / h;
            let scale3 = k.spiky3(0.0) / h;
            assert!((fd2 - k.spiky2_derivative(d)).abs() < 1e-6 * scale2, "d = {d}");
            assert!((fd3 - k.spiky3_derivative(d)).abs() < 1e-6 * scale3, "d = {d}");
        }
    }

    #[test]
    fn kernels_integrate_to_one_2d() {
        check_normalised::<Space2>();
    }

    #[test]
    fn kernels_integrate_to_one_3d() {
        check_normalised::<Space3>();
    }

    #[test]
    fn derivatives_match_finite_differences() {
        check_derivatives::<Space2>();
        check_derivatives::<Space3>();
    }

    /// Half the kernel lies beyond a wall through its centre, none beyond `h`; in between the
    /// fraction falls (3D checked against the closed form of the spiky² integral).
    #[test]
    fn wall_fractions() {
        for table in [wall_fraction_table::<Space2>(), wall_fraction_table::<Space3>()] {
            assert!((table[0] - 0.5).abs() < 1e-6, "{}", table[0]);
            assert!(table[WALL_SAMPLES - 1].abs() < 1e-9);
            assert!(table.windows(2).all(|w| w[1] < w[0] + 1e-12));
        }
        // 3D: 15 * integral_x^1 (1-r)^2 r (r-x) dr = 1.25 a^4 - 0.75 a^5 with a = 1 - x.
        let t = wall_fraction_table::<Space3>();
        let x: f64 = 0.5;
        let a = 1.0 - x;
        let exact = 1.25 * a.powi(4) - 0.75 * a.powi(5);
        let (phi, slope) = wall_fraction(&t, x, 1.0);
        assert!((phi - exact).abs() < 1e-3, "{phi} vs {exact}");
        assert!(slope < 0.0);
    }

    #[test]
    fn kernels_vanish_outside_support() {
        let k = Kernels::<Space3>::new(1.0);
        for d in [1.0, 1.5] {
            assert_eq!(k.spiky2(d), 0.0);
            assert_eq!(k.spiky3(d), 0.0);
            assert_eq!(k.poly6(d), 0.0);
            assert_eq!(k.spiky2_derivative(d), 0.0);
            assert_eq!(k.spiky3_derivative(d), 0.0);
        }
    }

    #[test]
    fn closed_forms_match_the_documented_formulas() {
        let (h, d) = (2.0, 0.5);
        let k2 = Kernels::<Space2>::new(h);
        assert!((k2.spiky2_derivative(d) - (-12.0 * (h - d) / (PI * h.powi(4)))).abs() < 1e-15);
        assert!((k2.spiky3_derivative(d) - (-30.0 * (h - d).powi(2) / (PI * h.powi(5)))).abs() < 1e-15);
        let k3 = Kernels::<Space3>::new(h);
        assert!((k3.spiky2_derivative(d) - (-15.0 * (h - d) / (PI * h.powi(5)))).abs() < 1e-15);
        assert!((k3.spiky3_derivative(d) - (-45.0 * (h - d).powi(2) / (PI * h.powi(6)))).abs() < 1e-15);
    }
}
