use godot::prelude::*;
use sph_core::{FluidParams, Solver, Space2};

use super::validate::Validator;

/// Which step advances the fluid.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum FluidSolver {
    /// The seed paper's force-based SPH: pressure and near pressure from an equation of state.
    /// Accurate; stiff water needs many small substeps (the water preset runs 20 per frame).
    Forces = 0,
    /// Position Based Fluids (Macklin & Müller 2013) on the seed's density kernel: a few
    /// constraint iterations per step keep the density near rest, stable at one or two steps
    /// per 60 Hz frame (the realtime preset). Ignores the pressure multipliers.
    PositionBased = 1,
}

impl From<FluidSolver> for Solver {
    fn from(s: FluidSolver) -> Self {
        match s {
            FluidSolver::Forces => Solver::Forces,
            FluidSolver::PositionBased => Solver::PositionBased,
        }
    }
}

impl From<Solver> for FluidSolver {
    fn from(s: Solver) -> Self {
        match s {
            Solver::Forces => FluidSolver::Forces,
            Solver::PositionBased => FluidSolver::PositionBased,
        }
    }
}

/// The physical parameters of a 2D fluid, as a resource so that presets can be saved as `.tres`
/// and shared between scenes. Lengths are in the node's local 2D units (pixels at scale 1, y
/// down), times in seconds. The equations are the seed paper's (eqs. 1-8). Changes apply live
/// while the simulation runs.
#[derive(GodotClass)]
#[class(tool, base = Resource)]
pub struct FluidParameters2D {
    /// The step: Forces (the seed's SPH, accurate, many substeps) or PositionBased (large steps
    /// for games). Changes apply live.
    #[export_group(name = "Solver")]
    #[export]
    solver: FluidSolver,
    /// PositionBased: constraint iterations per step (1 to 20). More is stiffer and costs
    /// about two neighbour passes each.
    #[export(range = (1.0, 20.0, 1.0))]
    iterations: i32,
    /// PositionBased: softening of the density constraint (dimensionless, 0.01 to 100; 1 is a
    /// full neighbourhood's own stiffness). Larger is softer: more compression, calmer splashes.
    #[export(range = (0.01, 100.0, 0.01, exp))]
    relaxation: f64,

    /// Smoothing radius h (px): how far a particle feels its neighbours; also the spatial-hash
    /// cell size. Larger is smoother and slower. Range 1 to 200 px.
    #[export_group(name = "Fluid")]
    #[export(range = (1.0, 200.0, 0.01, suffix = "px"))]
    smoothing_radius: f64,
    /// Rest density rho0 (mass/px^2) that pressure pushes towards (seed eq. 3). With mass 1 it is
    /// the number of particles per px^2: 1/spacing^2 for particles spawned at a grid spacing.
    /// Range 0 to 10.
    #[export(range = (0.0, 10.0, 0.00001))]
    target_density: f64,
    /// Particle spacing (px, 0.01 to 1000) that the rest density assumes: a ParticleSpawner2D
    /// with spacing 0 and particle_count 0 spawns at it. Spawned much closer or further apart,
    /// the fluid starts compressed (it explodes) or loose (it collapses). Water assumes 6.4 px.
    /// Changing it restarts a simulation whose spawner spawns at it.
    #[export(range = (0.01, 1000.0, 0.01, suffix = "px"))]
    particle_spacing: f64,
    /// Mass of one particle (mass units); scales density (eqs. 1, 2). Range 0.001 to 1000.
    #[export(range = (0.001, 1000.0, 0.001, exp))]
    particle_mass: f64,
    /// Gravity (px/s^2). Godot's own 2D default is (0, 980): y points down.
    #[export]
    gravity: Vector2,
    /// Scales every acceleration in the velocity update (seed eq. 8's constant 0.0005; 1 for
    /// real-time water). Dimensionless, range 0 to 10.
    #[export(range = (0.0, 10.0, 0.00001))]
    acceleration_scale: f64,

    /// Pressure multiplier k ((px/s)^2 px^2 per mass, seed eq. 3): stiffness against
    /// compression. Too low and the water compresses; too high needs a smaller time step.
    /// Range 0 to 1e11.
    #[export_group(name = "Pressure")]
    #[export(range = (0.0, 100000000000.0, 1.0))]
    pressure_multiplier: f64,
    /// Near-pressure multiplier (same unit as the pressure multiplier, seed eq. 4): a
    /// short-range repulsion that keeps particles from clumping. Range 0 to 1e11.
    #[export(range = (0.0, 100000000000.0, 1.0))]
    near_pressure_multiplier: f64,
    /// Forces: use max(P, 0) for the pressure, so that particles below the rest density (the
    /// free surface, a loose spawn) are not pulled together: no surface tension, no inward snap.
    #[export]
    clamp_negative_pressure: bool,

    /// Viscosity strength (px^2/s, seed eq. 8's constant 0.06): how fast neighbours' velocities
    /// even out. Range 0 to 100000.
    #[export_group(name = "Viscosity")]
    #[export(range = (0.0, 100000.0, 0.001))]
    viscosity_strength: f64,

    /// Share of the speed kept when a particle bounces off the bounds (0 = stops, 1 = elastic).
    #[export_group(name = "Bounds")]
    #[export(range = (0.0, 1.0, 0.01))]
    collision_damping: f64,

    /// Length of one substep (s). Smaller is more stable and more costly. Range 1e-5 to 0.05 s.
    #[export_group(name = "Time")]
    #[export(range = (0.00001, 0.05, 0.00001, suffix = "s"))]
    time_step: f64,
    /// Substeps per physics frame (1 to 64) in fixed mode: the simulated time per frame is
    /// substeps * time_step, whatever the frame's length (deterministic).
    #[export(range = (1.0, 64.0, 1.0))]
    pub(crate) substeps: i32,

    /// Speed limit (px/s, 1 to 1e6): every velocity is clamped to this length each substep, so
    /// one bad step cannot fling particles across the scene.
    #[export_group(name = "Stability")]
    #[export(range = (1.0, 1000000.0, 1.0, suffix = "px/s"))]
    max_speed: f64,
    /// Adaptive mode: each frame covers its real length with the fewest substeps that keep
    /// dt <= time_step, dt <= cfl_number * h / v_max and dt <= cfl_number * sqrt(h / a_max)
    /// (v_max and a_max from a recent frame), at most max_substeps.
    #[export]
    adaptive_substeps: bool,
    /// Safety factor of the adaptive bounds (0.01 to 1; smaller is safer and slower).
    #[export(range = (0.01, 1.0, 0.01))]
    cfl_number: f64,
    /// Most substeps an adaptive frame may take (1 to 256). Past it the frame simulates less
    /// time than it lasted (the fluid slows down instead of exploding) and a warning says so.
    #[export(range = (1.0, 256.0, 1.0))]
    max_substeps: i32,

    base: Base<Resource>,
}

#[godot_api]
impl IResource for FluidParameters2D {
    fn init(base: Base<Resource>) -> Self {
        Self::from_core(base, &FluidParams::water())
    }
}

#[godot_api]
impl FluidParameters2D {
    /// A new resource holding a named preset: `"water"`, `"realtime"` (water with the
    /// position-based solver at two steps per frame), `"accurate"` (the closest to the dam-break
    /// experiment, at several times water's cost), `"seed"` (the seed paper's constants) or
    /// `"viscous"`; null (with an error) for an unknown name.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        let Some(params) = preset_params(&name.to_string()) else {
            godot_error!(
                "FluidParameters2D.preset: unknown preset '{name}' (known: water, realtime, accurate, seed, viscous)"
            );
            return None;
        };
        Some(Self::from_params(&params))
    }
}

impl FluidParameters2D {
    /// A new resource holding `params`.
    pub fn from_params(params: &FluidParams<Space2>) -> Gd<Self> {
        Gd::from_init_fn(|base| Self::from_core(base, params))
    }
}

/// The physics of a named preset.
pub fn preset_params(name: &str) -> Option<FluidParams<Space2>> {
    match name {
        "water" => Some(FluidParams::water()),
        "realtime" => Some(FluidParams::realtime()),
        "accurate" => Some(FluidParams::accurate()),
        "seed" => Some(FluidParams::seed()),
        "viscous" => Some(FluidParams::viscous()),
        _ => None,
    }
}

impl FluidParameters2D {
    fn from_core(base: Base<Resource>, p: &FluidParams<Space2>) -> Self {
        FluidParameters2D {
            solver: p.solver.into(),
            iterations: p.iterations as i32,
            relaxation: p.relaxation,
            smoothing_radius: p.smoothing_radius,
            target_density: p.target_density,
            particle_spacing: p.particle_spacing,
            particle_mass: p.particle_mass,
            gravity: Vector2::new(p.gravity.x as f32, p.gravity.y as f32),
            acceleration_scale: p.acceleration_scale,
            pressure_multiplier: p.pressure_multiplier,
            near_pressure_multiplier: p.near_pressure_multiplier,
            clamp_negative_pressure: p.clamp_negative_pressure,
            viscosity_strength: p.viscosity_strength,
            collision_damping: p.collision_damping,
            time_step: p.time_step,
            substeps: p.substeps as i32,
            max_speed: p.max_speed,
            adaptive_substeps: p.adaptive_substeps,
            cfl_number: p.cfl_number,
            max_substeps: p.max_substeps as i32,
            base,
        }
    }

    /// The parameters as the solvers take them, out-of-range values clamped; `validator`
    /// collects a message for each. Bounds and interaction are the node's and stay as in `into`.
    pub fn to_core(&self, into: &mut FluidParams<Space2>, v: &mut Validator) {
        let d = FluidParams::<Space2>::water();
        into.solver = self.solver.into();
        into.iterations = v.check("iterations", self.iterations as f64, d.iterations as f64) as u32;
        into.relaxation = v.check("relaxation", self.relaxation, d.relaxation);
        into.smoothing_radius = v.check("smoothing_radius", self.smoothing_radius, d.smoothing_radius);
        into.target_density = v.check("target_density", self.target_density, d.target_density);
        into.particle_spacing = v.check("particle_spacing", self.particle_spacing, d.particle_spacing);
        into.particle_mass = v.check("particle_mass", self.particle_mass, d.particle_mass);
        let g = v.check_vector(
            "gravity",
            self.gravity,
            Vector2::new(d.gravity.x as f32, d.gravity.y as f32),
        );
        into.gravity = glam::DVec2::new(g.x as f64, g.y as f64);
        into.acceleration_scale = v.check("acceleration_scale", self.acceleration_scale, d.acceleration_scale);
        into.pressure_multiplier = v.check("pressure_multiplier", self.pressure_multiplier, d.pressure_multiplier);
        into.near_pressure_multiplier = v.check(
            "near_pressure_multiplier",
            self.near_pressure_multiplier,
            d.near_pressure_multiplier,
        );
        into.clamp_negative_pressure = self.clamp_negative_pressure;
        into.viscosity_strength = v.check("viscosity_strength", self.viscosity_strength, d.viscosity_strength);
        into.collision_damping = v.check("collision_damping", self.collision_damping, d.collision_damping);
        into.time_step = v.check("time_step", self.time_step, d.time_step);
        into.substeps = v.check("substeps", self.substeps as f64, d.substeps as f64) as u32;
        into.max_speed = v.check("max_speed", self.max_speed, d.max_speed);
        into.adaptive_substeps = self.adaptive_substeps;
        into.cfl_number = v.check("cfl_number", self.cfl_number, d.cfl_number);
        into.max_substeps = v.check("max_substeps", self.max_substeps as f64, d.max_substeps as f64) as u32;
    }
}
