//! A tank's first standing wave against linear theory, `w^2 = g k tanh(k d)` with `k = pi / L`
//! (a node in the middle, crests at the walls): water spawned at rest on the lattice with its
//! surface raised by `cos(k x)`, released. Shared by `tests/standing_waves.rs` and
//! `examples/standing_wave.rs`.

use sph_core::spawn::SpawnData;
use sph_core::{CpuSolver, FluidParams, Space};

/// The tank, in particle spacings.
#[derive(Clone, Copy, Debug)]
pub struct Tank {
    /// Its length along x, the wave's half wavelength.
    pub length: usize,
    /// The water's depth at rest, as spawned.
    pub depth: usize,
    /// 3D: its extent along z (the wave is uniform along it).
    pub width: usize,
    /// The spawned surface's amplitude, as a share of the depth.
    pub amplitude: f64,
}

/// What a run measured.
#[derive(Clone, Debug)]
pub struct Wave {
    /// Particles spawned.
    pub particles: usize,
    /// The water's depth, from its surface (the top particle of each column of the tank, plus
    /// half a spacing), averaged over the run: a pool that settles lower is judged by its own
    /// depth.
    pub depth: f64,
    /// The measured angular frequency (1/s), from the times the centre of mass crossed the
    /// tank's middle.
    pub frequency: f64,
    /// Linear theory's at the measured depth.
    pub theory: f64,
    /// How many crossings the frequency comes from.
    pub crossings: usize,
    /// Each half swing's largest excursion of the centre of mass (length).
    pub swings: Vec<f64>,
    /// Steps the solver rejected.
    pub rejected: u64,
}

impl Wave {
    /// The measured frequency over linear theory's.
    pub fn ratio(&self) -> f64 {
        self.frequency / self.theory
    }
}

/// Runs `params` (its bounds replaced by the tank's) for `seconds` and measures the wave. The
/// signal is the horizontal centre of mass: the sloshing mode moves it, the pool's vertical
/// bounce does not.
pub fn measure<S: Space>(params: &FluidParams<S>, tank: Tank, seconds: f64) -> Wave {
    let mut params = *params;
    let s = params.particle_spacing;
    let (l, d) = (tank.length as f64 * s, tank.depth as f64 * s);
    let down = params.gravity[1] > 0.0;
    params.bounds_min = S::splat(0.0);
    params.bounds_max = S::splat(tank.width as f64 * s);
    params.bounds_max[0] = l;
    params.bounds_max[1] = d * (1.0 + tank.amplitude) + 20.0 * s;
    let top = params.bounds_max[1];
    let up = |p: &S::Vector| if down { top - p[1] } else { p[1] };
    let k = std::f64::consts::PI / l;
    let rows = if S::DIM == 3 { tank.width } else { 1 };
    let mut positions = Vec::new();
    for i in 0..tank.length {
        let x = (i as f64 + 0.5) * s;
        let layers = ((d * (1.0 + tank.amplitude * (k * x).cos())) / s).round() as usize;
        for j in 0..layers {
            let height = (j as f64 + 0.5) * s;
            for r in 0..rows {
                let mut p = S::splat((r as f64 + 0.5) * s);
                p[0] = x;
                p[1] = if down { top - height } else { height };
                positions.push(p);
            }
        }
    }
    let velocities = vec![S::splat(0.0); positions.len()];
    let mut solver = CpuSolver::new(SpawnData { positions, velocities });
    let n = solver.len() as f64;
    let frame = params.time_step * f64::from(params.substeps);
    let frames = (seconds / frame).round() as usize;
    let mut signal = Vec::with_capacity(frames);
    let mut depth = 0.0;
    let mut tops = vec![0.0f64; tank.length];
    for f in 1..=frames {
        solver.step_frame(&params);
        let p = solver.positions();
        signal.push((f as f64 * frame, p.iter().map(|p| p[0]).sum::<f64>() / n - 0.5 * l));
        tops.fill(0.0);
        for q in p {
            let column = ((q[0] / s) as usize).min(tank.length - 1);
            tops[column] = tops[column].max(up(q));
        }
        depth += (tops.iter().sum::<f64>() / tank.length as f64 + 0.5 * s) / frames as f64;
    }
    // A crossing counts after a half swing of at least a fifth of the one before it (and of a
    // thousandth of a spacing), so that jitter about the middle does not.
    let mut crossings = Vec::new();
    let mut swings: Vec<f64> = Vec::new();
    let mut peak = 0.0f64;
    for w in signal.windows(2) {
        let ((ta, a), (tb, b)) = (w[0], w[1]);
        if a.abs() > peak.abs() {
            peak = a;
        }
        let last = swings.last().copied().unwrap_or(0.0);
        if a * peak > 0.0 && b * peak <= 0.0 && peak.abs() > (0.2 * last).max(1e-3 * s) {
            crossings.push(ta + (tb - ta) * a / (a - b));
            swings.push(peak.abs());
            peak = 0.0;
        }
    }
    // Two crossings a half period apart.
    let frequency = match (crossings.first(), crossings.last()) {
        (Some(first), Some(last)) if crossings.len() >= 2 => {
            std::f64::consts::PI * (crossings.len() - 1) as f64 / (last - first)
        }
        _ => f64::NAN,
    };
    let g = S::dot(params.gravity, params.gravity).sqrt() * params.acceleration_scale;
    Wave {
        particles: solver.len(),
        depth,
        frequency,
        theory: (g * k * (k * depth).tanh()).sqrt(),
        crossings: crossings.len(),
        swings,
        rejected: solver.rejected_count(),
    }
}
