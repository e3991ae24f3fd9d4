//! The physical parameters as resources, one class per dimension (each with the units and
//! ranges of its node: pixels in 2D, metres in 3D), and their presets.

use godot::prelude::*;
use sph_core::{FluidParams, Solver, Space, Space2, Space3};

use super::validate::Validator;

/// Which step advances the fluid.
#[derive(GodotConvert, Var, Export, Clone, Copy, Debug, PartialEq, Eq)]
#[godot(via = i64)]
pub enum FluidSolver {
    /// Force-based SPH: pressure and near pressure from an equation of state.
    /// Accurate; stiff water needs many small substeps (the water preset runs 20 per frame).
    Forces = 0,
    /// Position Based Fluids (Macklin & Müller 2013) on the Forces solver's density kernel: a few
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
/// down), times in seconds. The equations are those the README describes. Changes apply live
/// while the simulation runs.
#[derive(GodotClass)]
#[class(tool, base = Resource)]
pub struct FluidParameters2D {
    /// The step: Forces (SPH with an equation of state, accurate, many substeps) or PositionBased (large steps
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
    /// PositionBased: how much the tank's walls count as water at rest in the density
    /// constraint (dimensionless, 0 to 1). 1 (the presets): water beside a wall or on the floor
    /// has a full neighbourhood and keeps its volume. 0: the walls count as empty space, and the
    /// water near them is squeezed (a settled column then fills less than its height: a 3D one
    /// six particles deep half). Colliders always count in full.
    #[export(range = (0.0, 1.0, 0.01))]
    wall_fill: f64,

    /// Smoothing radius h (px): how far a particle feels its neighbours; also the spatial-hash
    /// cell size. Larger is smoother and slower. Range 1 to 200 px.
    #[export_group(name = "Fluid")]
    #[export(range = (1.0, 200.0, 0.01, suffix = "px"))]
    smoothing_radius: f64,
    /// Rest density rho0 (mass/px^2) that pressure pushes towards. With mass 1 it is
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
    /// Scales every acceleration in the velocity update (0.0005 in the seed preset; 1 for
    /// real-time water). Dimensionless, range 0 to 10.
    #[export(range = (0.0, 10.0, 0.00001))]
    acceleration_scale: f64,

    /// Pressure multiplier k ((px/s)^2 px^2 per mass, P = k (rho - rho0)): stiffness against
    /// compression. Too low and the water compresses; too high needs a smaller time step.
    /// Range 0 to 1e11.
    #[export_group(name = "Pressure")]
    #[export(range = (0.0, 100000000000.0, 1.0))]
    pressure_multiplier: f64,
    /// Near-pressure multiplier (same unit as the pressure multiplier, Pn = kn near_density): a
    /// short-range repulsion that keeps particles from clumping. Range 0 to 1e11.
    #[export(range = (0.0, 100000000000.0, 1.0))]
    near_pressure_multiplier: f64,

    /// Viscosity strength (px^2/s; 0.06 in the seed preset): how fast neighbours' velocities
    /// even out. Range 0 to 100000.
    #[export_group(name = "Viscosity")]
    #[export(range = (0.0, 100000.0, 0.001))]
    viscosity_strength: f64,

    /// Share of the speed kept when a particle bounces off the bounds or a collider (0 = stops,
    /// 1 = elastic). Dimensionless, range 0 to 1.
    #[export_group(name = "Bounds and colliders")]
    #[export(range = (0.0, 1.0, 0.01))]
    collision_damping: f64,
    /// Share of the speed along a collider's surface lost at each contact (0 = slips, 1 =
    /// sticks). Dimensionless, range 0 to 1. The tank's walls have no friction.
    #[export(range = (0.0, 1.0, 0.01))]
    collision_friction: f64,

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
        Self::from_core(base, &FluidParams::<Space2>::water())
    }
}

#[godot_api]
impl FluidParameters2D {
    /// A new resource holding a named preset: `"water"`, `"realtime"` (water with the
    /// position-based solver at two steps per frame), `"accurate"` (the closest to the dam-break
    /// experiment: water with a tenth of its near pressure, at water's cost), `"seed"` (the seed
    /// preset: gravity and pressure scaled by 0.0005, slow motion) or `"viscous"`; null (with an
    /// error) for an unknown name.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        let params = preset_params_2d(&name.to_string(), "FluidParameters2D")?;
        Some(Self::from_params(&params))
    }
}

impl FluidParameters2D {
    /// A new resource holding `params`.
    pub fn from_params(params: &FluidParams<Space2>) -> Gd<Self> {
        Gd::from_init_fn(|base| Self::from_core(base, params))
    }

    fn from_core(base: Base<Resource>, p: &FluidParams<Space2>) -> Self {
        FluidParameters2D {
            solver: p.solver.into(),
            iterations: p.iterations as i32,
            relaxation: p.relaxation,
            wall_fill: p.wall_fill,
            smoothing_radius: p.smoothing_radius,
            target_density: p.target_density,
            particle_spacing: p.particle_spacing,
            particle_mass: p.particle_mass,
            gravity: Vector2::new(p.gravity.x as f32, p.gravity.y as f32),
            acceleration_scale: p.acceleration_scale,
            pressure_multiplier: p.pressure_multiplier,
            near_pressure_multiplier: p.near_pressure_multiplier,
            viscosity_strength: p.viscosity_strength,
            collision_damping: p.collision_damping,
            collision_friction: p.collision_friction,
            time_step: p.time_step,
            substeps: p.substeps as i32,
            max_speed: p.max_speed,
            adaptive_substeps: p.adaptive_substeps,
            cfl_number: p.cfl_number,
            max_substeps: p.max_substeps as i32,
            base,
        }
    }

    /// The parameters of `resource` as the solvers take them, out-of-range values clamped;
    /// `v` collects a message for each. Bounds and interaction are the node's and stay as in
    /// `into`.
    pub fn to_core(resource: &Gd<Self>, into: &mut FluidParams<Space2>, v: &mut Validator) {
        let d = FluidParams::<Space2>::water();
        scalars_to_core(&resource.clone().upcast(), into, &d, v);
        let fallback = Vector2::new(d.gravity.x as f32, d.gravity.y as f32);
        let g = v.check_vector("gravity", resource.bind().gravity, fallback);
        into.gravity = glam::DVec2::new(g.x as f64, g.y as f64);
    }
}

/// The physics of a named 2D preset (an error naming `class` for an unknown name).
pub fn preset_params_2d(name: &str, class: &str) -> Option<FluidParams<Space2>> {
    match name {
        "water" => Some(FluidParams::<Space2>::water()),
        "realtime" => Some(FluidParams::<Space2>::realtime()),
        "accurate" => Some(FluidParams::<Space2>::accurate()),
        "seed" => Some(FluidParams::<Space2>::seed()),
        "viscous" => Some(FluidParams::<Space2>::viscous()),
        _ => unknown_preset(name, class),
    }
}

/// The physics of a named 3D preset (an error naming `class` for an unknown name).
pub fn preset_params_3d(name: &str, class: &str) -> Option<FluidParams<Space3>> {
    match name {
        "water" => Some(FluidParams::<Space3>::water()),
        "realtime" => Some(FluidParams::<Space3>::realtime()),
        "seed" => Some(FluidParams::<Space3>::seed()),
        "viscous" => Some(FluidParams::<Space3>::viscous()),
        _ => unknown_preset(name, class),
    }
}

fn unknown_preset<T>(name: &str, class: &str) -> Option<T> {
    let known = if class.ends_with("2D") {
        "water, realtime, accurate, seed, viscous"
    } else {
        "water, realtime, seed, viscous"
    };
    godot_error!("{class}.preset: unknown preset '{name}' (known: {known})");
    None
}

/// A number property of `resource` (an int or a float), NaN when it is neither.
fn number(resource: &Gd<Resource>, name: &str) -> f64 {
    let value = resource.get(name);
    match value.get_type() {
        VariantType::INT => value.to::<i64>() as f64,
        VariantType::FLOAT => value.to::<f64>(),
        _ => f64::NAN,
    }
}

/// The scalar parameters that both dimensions' resources hold under the same names, validated
/// into `into` (`d` gives the fallback for a non-finite value).
fn scalars_to_core<S: Space>(
    resource: &Gd<Resource>,
    into: &mut FluidParams<S>,
    d: &FluidParams<S>,
    v: &mut Validator,
) {
    let mut check = |name: &str, fallback: f64| v.check(name, number(resource, name), fallback);
    into.iterations = check("iterations", d.iterations as f64) as u32;
    into.relaxation = check("relaxation", d.relaxation);
    into.wall_fill = check("wall_fill", d.wall_fill);
    into.smoothing_radius = check("smoothing_radius", d.smoothing_radius);
    into.target_density = check("target_density", d.target_density);
    into.particle_spacing = check("particle_spacing", d.particle_spacing);
    into.particle_mass = check("particle_mass", d.particle_mass);
    into.acceleration_scale = check("acceleration_scale", d.acceleration_scale);
    into.pressure_multiplier = check("pressure_multiplier", d.pressure_multiplier);
    into.near_pressure_multiplier = check("near_pressure_multiplier", d.near_pressure_multiplier);
    into.viscosity_strength = check("viscosity_strength", d.viscosity_strength);
    into.collision_damping = check("collision_damping", d.collision_damping);
    into.collision_friction = check("collision_friction", d.collision_friction);
    into.time_step = check("time_step", d.time_step);
    into.substeps = check("substeps", d.substeps as f64) as u32;
    into.max_speed = check("max_speed", d.max_speed);
    into.cfl_number = check("cfl_number", d.cfl_number);
    into.max_substeps = check("max_substeps", d.max_substeps as f64) as u32;
    into.solver = match number(resource, "solver") as i64 {
        1 => Solver::PositionBased,
        _ => Solver::Forces,
    };
    into.adaptive_substeps = resource.get("adaptive_substeps").try_to::<bool>().unwrap_or(false);
}

/// The physical parameters of a 3D fluid, as a resource (save presets as `.tres`). Lengths are
/// in metres (Godot's 3D unit, y up), times in seconds, mass in arbitrary units (the presets use
/// 1, so densities are particles per m³). The equations are those of the 2D fluid in three
/// dimensions. Changes apply live while the simulation runs.
#[derive(GodotClass)]
#[class(tool, base = Resource)]
pub struct FluidParameters3D {
    /// The step: Forces (SPH with pressure and near pressure, accurate, many substeps) or
    /// PositionBased (large steps for games, the default). Changes apply live.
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
    /// PositionBased: how much the tank's walls count as water at rest in the density
    /// constraint (dimensionless, 0 to 1). 1 (the presets): water beside a wall or on the floor
    /// has a full neighbourhood and keeps its volume. 0: the walls count as empty space, and the
    /// water near them is squeezed (a settled column then fills less than its height: a 3D one
    /// six particles deep half). Colliders always count in full.
    #[export(range = (0.0, 1.0, 0.01))]
    wall_fill: f64,

    /// Smoothing radius h (m): how far a particle feels its neighbours; also the spatial-hash
    /// cell size. About twice the spawn spacing. Range 0.001 to 10 m.
    #[export_group(name = "Fluid")]
    #[export(range = (0.001, 10.0, 0.0001, suffix = "m"))]
    smoothing_radius: f64,
    /// Rest density rho0 (mass/m³) that the fluid keeps. With mass 1 it is about the number of
    /// particles per m³, 1/spacing³ (the presets use the exact kernel sum of the spawn lattice).
    /// Range 0 to 1e9.
    #[export(range = (0.0, 1000000000.0, 0.001))]
    target_density: f64,
    /// Particle spacing (m, 0.0001 to 10) that the rest density assumes: a ParticleSpawner3D
    /// with spacing 0 and particle_count 0 spawns at it. Spawned much closer or further apart,
    /// the fluid starts compressed (it explodes) or loose (it collapses). The presets assume
    /// 0.025 m. Changing it restarts a simulation whose spawner spawns at it.
    #[export(range = (0.0001, 10.0, 0.0001, suffix = "m"))]
    particle_spacing: f64,
    /// Mass of one particle (mass units); scales density. Range 1e-6 to 1000.
    #[export(range = (0.000001, 1000.0, 0.000001, exp))]
    particle_mass: f64,
    /// Gravity (m/s²). Godot's own 3D default is (0, -9.8, 0): y points up.
    #[export]
    gravity: Vector3,
    /// Scales gravity and pressure in the velocity update (the report's 0.0005; 1 for
    /// real-time water). Dimensionless, range 0 to 10.
    #[export(range = (0.0, 10.0, 0.00001))]
    acceleration_scale: f64,

    /// Forces: pressure multiplier k ((m/s)² m³ per mass): stiffness against compression; the
    /// sound speed is sqrt(k rho0 / mass). Range 0 to 1e11.
    #[export_group(name = "Pressure")]
    #[export(range = (0.0, 100000000000.0, 0.000001))]
    pressure_multiplier: f64,
    /// Forces: near-pressure multiplier (same unit): a short-range repulsion that keeps
    /// particles from clumping. Range 0 to 1e11.
    #[export(range = (0.0, 100000000000.0, 0.000001))]
    near_pressure_multiplier: f64,

    /// Viscosity strength (m³/s): how fast neighbours' velocities even out (relative velocities
    /// relax at about strength * rho0 / mass per second). Range 0 to 100.
    #[export_group(name = "Viscosity")]
    #[export(range = (0.0, 100.0, 0.0000001))]
    viscosity_strength: f64,

    /// Share of the speed kept when a particle bounces off the bounds or a collider (0 = stops,
    /// 1 = elastic). Dimensionless, range 0 to 1.
    #[export_group(name = "Bounds and colliders")]
    #[export(range = (0.0, 1.0, 0.01))]
    collision_damping: f64,
    /// Share of the speed along a collider's surface lost at each contact (0 = slips, 1 =
    /// sticks). Dimensionless, range 0 to 1. The tank's walls have no friction.
    #[export(range = (0.0, 1.0, 0.01))]
    collision_friction: f64,

    /// Length of one substep (s). Smaller is more stable and more costly. Range 1e-5 to 0.05 s.
    #[export_group(name = "Time")]
    #[export(range = (0.00001, 0.05, 0.00001, suffix = "s"))]
    time_step: f64,
    /// Substeps per physics frame (1 to 64) in fixed mode: the simulated time per frame is
    /// substeps * time_step, whatever the frame's length (deterministic).
    #[export(range = (1.0, 64.0, 1.0))]
    substeps: i32,

    /// Speed limit (m/s, 0.01 to 10000): every velocity is clamped to this length each substep,
    /// so one bad step cannot fling particles across the scene.
    #[export_group(name = "Stability")]
    #[export(range = (0.01, 10000.0, 0.01, suffix = "m/s"))]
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
impl IResource for FluidParameters3D {
    fn init(base: Base<Resource>) -> Self {
        Self::from_core(base, &FluidParams::<Space3>::realtime())
    }
}

#[godot_api]
impl FluidParameters3D {
    /// A new resource holding a named preset: `"realtime"` (the position-based solver at two
    /// steps per frame, the default), `"water"` (the force-based reference, 50 substeps per
    /// frame), `"seed"` (the report's scaling: slow motion) or `"viscous"`; null (with an
    /// error) for an unknown name.
    #[func]
    fn preset(name: GString) -> Option<Gd<Self>> {
        let params = preset_params_3d(&name.to_string(), "FluidParameters3D")?;
        Some(Self::from_params(&params))
    }
}

impl FluidParameters3D {
    /// A new resource holding `params`.
    pub fn from_params(params: &FluidParams<Space3>) -> Gd<Self> {
        Gd::from_init_fn(|base| Self::from_core(base, params))
    }

    fn from_core(base: Base<Resource>, p: &FluidParams<Space3>) -> Self {
        FluidParameters3D {
            solver: p.solver.into(),
            iterations: p.iterations as i32,
            relaxation: p.relaxation,
            wall_fill: p.wall_fill,
            smoothing_radius: p.smoothing_radius,
            target_density: p.target_density,
            particle_spacing: p.particle_spacing,
            particle_mass: p.particle_mass,
            gravity: Vector3::new(p.gravity.x as f32, p.gravity.y as f32, p.gravity.z as f32),
            acceleration_scale: p.acceleration_scale,
            pressure_multiplier: p.pressure_multiplier,
            near_pressure_multiplier: p.near_pressure_multiplier,
            viscosity_strength: p.viscosity_strength,
            collision_damping: p.collision_damping,
            collision_friction: p.collision_friction,
            time_step: p.time_step,
            substeps: p.substeps as i32,
            max_speed: p.max_speed,
            adaptive_substeps: p.adaptive_substeps,
            cfl_number: p.cfl_number,
            max_substeps: p.max_substeps as i32,
            base,
        }
    }

    /// As [`FluidParameters2D::to_core`], in 3D.
    pub fn to_core(resource: &Gd<Self>, into: &mut FluidParams<Space3>, v: &mut Validator) {
        let d = FluidParams::<Space3>::realtime();
        scalars_to_core(&resource.clone().upcast(), into, &d, v);
        let fallback = Vector3::new(d.gravity.x as f32, d.gravity.y as f32, d.gravity.z as f32);
        let g = v.check_vector("gravity", resource.bind().gravity, fallback);
        into.gravity = glam::DVec3::new(g.x as f64, g.y as f64, g.z as f64);
    }
}
