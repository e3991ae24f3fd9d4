//! Simulation parameters and presets.
//!
//! Units: lengths in world units (2D presets: Godot pixels, y grows down),
//! time in seconds, mass in arbitrary mass units (the presets use `m = 1`, so
//! densities are particle counts per unit area).

use glam::{DVec2, DVec3};

use crate::kernels::Kernels;
use crate::space::{Space, Space2, Space3};

pub mod stability;
pub mod table;
pub mod validate;

pub use validate::{Issue, IssueKind, Preset, SolverPreset};

/// Which step advances the fluid.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Solver {
    /// The seed paper's force-based SPH (pressure and near pressure from an equation of state,
    /// explicit in time): accurate, but stiff water needs many small substeps.
    #[default]
    Forces,
    /// Position Based Fluids (Macklin & Müller 2013) on the seed's density kernel: a few Jacobi
    /// iterations per step project the particles towards the rest density, so it stays stable
    /// at one or two steps per 60 Hz frame. Pressure and near pressure are not used.
    PositionBased,
}

/// Everything the SPH step needs besides the particle state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidParams<S: Space> {
    /// Smoothing radius `h` (length): kernel support and hash cell edge.
    pub smoothing_radius: f64,
    /// Rest density `rho0` (mass / length^DIM). Matches the spawn spacing `s`
    /// when `rho0` is about `m / s^DIM` (see [`FluidParams::water`]).
    pub target_density: f64,
    /// Spawn spacing `s` (length) that `target_density` assumes; a spawner given neither a
    /// spacing nor a count spawns at it, so that the fluid starts at rest.
    pub particle_spacing: f64,
    /// Pressure stiffness `k`: `P = k (rho - rho0)`. The sound speed is about
    /// `c = sqrt(acceleration_scale * k * rho0 / m)` (length / time).
    pub pressure_multiplier: f64,
    /// Near-pressure stiffness `kn`: `Pn = kn * near_density`. Purely
    /// repulsive at short range; keeps particles from pairing up.
    pub near_pressure_multiplier: f64,
    /// Viscosity strength `mu` (length^DIM / time): velocity change per second
    /// is `mu * sum_j (v_j - v_i) poly6(d_ij)`. Relative velocities relax at
    /// roughly `mu * rho0 / m` per second.
    pub viscosity_strength: f64,
    /// Factor `s_a` applied to the external and pressure accelerations
    /// (not to viscosity); the seed paper's 0.0005, 1 for the water preset.
    pub acceleration_scale: f64,
    /// Mass `m` of every particle.
    pub particle_mass: f64,
    /// Gravity (length / time²); before `acceleration_scale`.
    pub gravity: S::Vector,
    /// Lower corner of the box the particles are kept in (length).
    pub bounds_min: S::Vector,
    /// Upper corner of the box the particles are kept in (length).
    pub bounds_max: S::Vector,
    /// Fraction of the normal speed kept when bouncing off a wall (0..1).
    pub collision_damping: f64,
    /// Fraction of the speed along a collider's surface lost at each contact (0 = slip, 1 =
    /// sticks). The tank's walls have no friction.
    pub collision_friction: f64,
    /// Duration of one substep (seconds).
    pub time_step: f64,
    /// Substeps per frame: one frame advances `substeps * time_step` seconds.
    pub substeps: u32,
    /// Centre of the pointer interaction (length).
    pub interaction_point: S::Vector,
    /// Radius of the pointer interaction (length).
    pub interaction_radius: f64,
    /// Acceleration towards the interaction point at its centre, falling
    /// linearly to 0 at the radius (length / time², before
    /// `acceleration_scale`); negative pushes away, 0 turns it off.
    pub interaction_strength: f64,
    /// Speed limit (length / time): every velocity is clamped to this length
    /// each substep, so that one bad step cannot fling particles arbitrarily far.
    pub max_speed: f64,
    /// Choose each frame's substeps from the frame time and the CFL bounds of
    /// [`crate::timestep::plan_substeps`] instead of `substeps` of `time_step`.
    pub adaptive_substeps: bool,
    /// Safety factor `C` of the adaptive bounds `dt <= C h / v_max` and
    /// `dt <= C sqrt(h / a_max)` (dimensionless, 0..1).
    pub cfl_number: f64,
    /// Most substeps an adaptive frame may take; past it the frame simulates
    /// less time than it lasted (the fluid slows down rather than explodes).
    pub max_substeps: u32,
    /// Which step advances the fluid.
    pub solver: Solver,
    /// [`Solver::PositionBased`]: Jacobi iterations of the density constraint per step.
    pub iterations: u32,
    /// [`Solver::PositionBased`]: relaxation of the density constraint, relative to a full
    /// neighbourhood's constraint gradient (dimensionless; the denominator gets `relaxation /
    /// h²`, at the presets' spacing 1.25 times a rest neighbourhood's sum of squared
    /// gradients). About 1 suits the Jacobi iterations: both particles of a pair move by both
    /// multipliers, so halved multipliers correct a uniformly compressed neighbourhood about
    /// once. Smaller is stiffer and jitters; larger is softer and calmer.
    pub relaxation: f64,
    /// [`Solver::PositionBased`]: the mean compression (a fraction of the rest density, over
    /// every particle, the uncompressed counting 0) at which a step's iterations stop early;
    /// `iterations` is then the most a step runs. 0 runs every iteration.
    pub max_density_error: f64,
    /// [`Solver::PositionBased`]: how much the tank's walls count as fluid at rest in the
    /// density constraint (0 to 1). At 1 the fluid beside a wall or on the floor has a full
    /// neighbourhood and keeps its volume; at 0 the walls count as empty space, and the fluid
    /// near them is squeezed until it counts as dense enough (a settled 3D column six particles
    /// deep then fills half its height). Colliders always count in full.
    pub wall_fill: f64,
    /// The tank's walls are an open edge (a node's `remove_outside_bounds`): nothing holds the
    /// particles in, and a particle outside the bounds at a step's start is removed.
    pub open_bounds: bool,
}

/// Particle spacing (px) the 2D presets assume for their rest density.
pub const WATER_SPACING_2D: f64 = 6.4;

impl FluidParams<Space2> {
    /// Water in a Godot 2D scene: pixels, y down, `g = 980 px/s²`, an
    /// 800 x 500 px tank, particles spawned [`WATER_SPACING_2D`] apart.
    ///
    /// * `h = 2.5 s = 16 px`: about 20 neighbours per particle.
    /// * `rho0 = 0.026 px⁻²`: the spiky² sum of a square lattice of spacing
    ///   `s` is `1.052 / s²`, 1.2% under `rho0`. The near pressure acts as a
    ///   background pressure that holds the settled fluid below `rho0`, by
    ///   about `mean(Pn) / (k rho0)`: 1.7% at `kn = 3e7` (0.1.0, when the spawn
    ///   started at rest), about a fifth of that at this `kn`, so the spawn
    ///   starts about 1% loose and settles.
    /// * `k = 1.5e9`: sound speed `c = sqrt(k rho0) ≈ 6200 px/s`, about 7x the
    ///   fastest bulk flow of a 400 px dam break (`sqrt(2 g H) ≈ 890 px/s`),
    ///   so density varies by about 2%.
    /// * `kn = 6e6` (0.4% of `k`): enough to stop particles pairing up. The
    ///   near pressure acts as a surface tension: at five times this (`3e7`,
    ///   the value in 0.1.0) the first standing wave of a tank 96
    ///   spacings long ran 1.5 times as fast as linear theory says, at this
    ///   value within 1% in a tank 192 long (`tests/standing_waves.rs`).
    /// * `mu = 500 px²/s`: relative velocities relax at about 13/s; a dam
    ///   break in the tank calms down within about 10 s.
    /// * `dt = 1/1200 s`, 20 substeps (one 60 Hz frame): `dt ≈ 0.16 h / c`;
    ///   the step blows up between 2x and 2.5x this `dt`.
    pub fn water() -> Self {
        Self {
            smoothing_radius: 2.5 * WATER_SPACING_2D,
            target_density: 0.026,
            particle_spacing: WATER_SPACING_2D,
            pressure_multiplier: 1.5e9,
            near_pressure_multiplier: 6e6,
            viscosity_strength: 500.0,
            acceleration_scale: 1.0,
            particle_mass: 1.0,
            gravity: DVec2::new(0.0, 980.0),
            bounds_min: DVec2::ZERO,
            bounds_max: DVec2::new(800.0, 500.0),
            collision_damping: 0.3,
            collision_friction: 0.0,
            time_step: 1.0 / 1200.0,
            substeps: 20,
            interaction_point: DVec2::ZERO,
            interaction_radius: 100.0,
            interaction_strength: 0.0,
            // Five times the fastest jets of a dam break (~2000 px/s), about half
            // the CFL speed h / time_step = 19200 px/s.
            max_speed: 10000.0,
            adaptive_substeps: false,
            cfl_number: 0.4,
            max_substeps: 64,
            solver: Solver::Forces,
            iterations: 2,
            relaxation: 1.0,
            max_density_error: 0.0,
            wall_fill: 1.0,
            open_bounds: false,
        }
    }

    /// Water for games: [`Self::water`] advanced by the position-based solver in two steps of
    /// 1/120 s per 60 Hz frame, with two constraint iterations per step: a fifth of the
    /// neighbour passes per frame of [`Self::water`] (its accuracy is in `docs/benchmarks.md`).
    /// More iterations compress less (a deeper column needs more).
    pub fn realtime() -> Self {
        Self {
            solver: Solver::PositionBased,
            time_step: 1.0 / 120.0,
            substeps: 2,
            ..Self::water()
        }
    }

    /// The dam break closest to experiment: [`Self::water`] with half its near pressure
    /// (`kn = 3e6`, a tenth of the `3e7` water had in 0.1.0). The near pressure is a background
    /// pressure that makes the surge lag behind Martin & Moyce's; `3e6` still keeps particles
    /// from pairing up, and of the fractions of `3e7` it is the one whose front lies closest to
    /// the experiment (`docs/benchmarks.md`, the convergence table). The cost is water's: the
    /// same step and substeps.
    pub fn accurate() -> Self {
        Self {
            near_pressure_multiplier: 3e6,
            ..Self::water()
        }
    }

    /// The seed paper's settings: `acceleration_scale = 0.0005` and
    /// `viscosity_strength = 0.06`, everything else as [`Self::water`].
    ///
    /// Gravity and pressure are both scaled by `s_a`, so this is water in slow
    /// motion (time stretched by `1 / sqrt(s_a)`, about 45x) with almost no
    /// viscosity.
    pub fn seed() -> Self {
        Self {
            acceleration_scale: 0.0005,
            viscosity_strength: 0.06,
            ..Self::water()
        }
    }
}

/// The realtime preset: what a new resource and a node without parameters use.
impl Default for FluidParams<Space2> {
    fn default() -> Self {
        Self::realtime()
    }
}

/// The realtime preset: what a new resource and a node without parameters use.
impl Default for FluidParams<Space3> {
    fn default() -> Self {
        Self::realtime()
    }
}

impl FluidParams<Space2> {
    /// Honey-like: the water preset with strong viscosity and a soft bounce.
    pub fn viscous() -> Self {
        Self {
            viscosity_strength: 4000.0,
            collision_damping: 0.2,
            ..Self::water()
        }
    }
}

/// Particle spacing (m) the 3D presets assume for their rest density.
pub const WATER_SPACING_3D: f64 = 0.025;

impl FluidParams<Space3> {
    /// Water in a Godot 3D scene, for games: metres, y up, `g = 9.8 m/s²`, a 1.6 x 1.0 x 0.6 m
    /// tank, particles spawned [`WATER_SPACING_3D`] apart, advanced by the position-based solver
    /// in two steps of 1/120 s per 60 Hz frame with three constraint iterations (a 3D column is
    /// deeper in particles than the 2D presets' and compresses more per iteration).
    ///
    /// * `h = 2 s = 5 cm`: about 33 neighbours per particle (2.5 s would give 65, twice the
    ///   cost of every neighbour pass).
    /// * `rho0`: the spiky² sum of the cubic spawn lattice ([`Kernels::lattice_density`]), so
    ///   the spawn starts at rest (about 6.2e4 m⁻³ with `m = 1`).
    /// * `mu`: relative velocities relax at about 13/s, as in 2D (`mu rho0 / m`).
    /// * `max_speed = 30 m/s`: about ten times the fastest flow of a 0.6 m dam break
    ///   (`sqrt(2 g H) ≈ 3.4 m/s`).
    pub fn realtime() -> Self {
        let spacing = WATER_SPACING_3D;
        let h = 2.0 * spacing;
        let rest = Kernels::<Space3>::new(h).lattice_density(spacing, 1.0);
        Self {
            smoothing_radius: h,
            target_density: rest,
            particle_spacing: spacing,
            // c = 7 sqrt(2 g H) ≈ 24 m/s for the force solver: k = c² / rho0 (m = 1).
            pressure_multiplier: 24.0 * 24.0 / rest,
            // A near pressure of 0.4% of k: at 2% (0.1.0) it acted as a surface tension, and a
            // tank's first standing wave ran 1.28 times as fast as linear theory says.
            near_pressure_multiplier: 0.004 * 24.0 * 24.0 / rest,
            viscosity_strength: 13.0 / rest,
            acceleration_scale: 1.0,
            particle_mass: 1.0,
            gravity: DVec3::new(0.0, -9.8, 0.0),
            bounds_min: DVec3::ZERO,
            bounds_max: DVec3::new(1.6, 1.0, 0.6),
            collision_damping: 0.3,
            collision_friction: 0.0,
            time_step: 1.0 / 120.0,
            substeps: 2,
            interaction_point: DVec3::ZERO,
            interaction_radius: 0.3,
            interaction_strength: 0.0,
            max_speed: 30.0,
            adaptive_substeps: false,
            cfl_number: 0.4,
            max_substeps: 64,
            solver: Solver::PositionBased,
            iterations: 3,
            relaxation: 1.0,
            max_density_error: 0.0,
            wall_fill: 1.0,
            open_bounds: false,
        }
    }

    /// The force-based reference in 3D: [`Self::realtime`]'s fluid with the seed's pressure and
    /// near pressure, sound speed about 24 m/s (seven times the fastest flow), and substeps of
    /// `0.16 h / c ≈ 1/3000 s`, 50 per 60 Hz frame: accurate and costly. Its first standing wave
    /// in a tank 128 spacings long and 32 deep runs at 1.038 of linear theory; at the 2% near
    /// pressure of 0.1.0 it ran at 1.28 in one 64 long (`examples/standing_wave.rs`).
    pub fn water() -> Self {
        Self {
            solver: Solver::Forces,
            time_step: 1.0 / 3000.0,
            substeps: 50,
            ..Self::realtime()
        }
    }

    /// The seed paper's scaling in 3D: [`Self::water`] with `acceleration_scale = 0.0005` and
    /// almost no viscosity, water in slow motion (about 45x).
    pub fn seed() -> Self {
        Self {
            acceleration_scale: 0.0005,
            viscosity_strength: 0.06 / 500.0 * Self::realtime().viscosity_strength,
            ..Self::water()
        }
    }

    /// Honey-like: [`Self::realtime`] with eight times the viscosity and a soft bounce.
    pub fn viscous() -> Self {
        Self {
            viscosity_strength: 8.0 * Self::realtime().viscosity_strength,
            collision_damping: 0.2,
            ..Self::realtime()
        }
    }
}
