//! The declaration of every user-facing parameter: its name, kind, inspector group, doc, and
//! each dimension's unit and range. It is the one source the build scripts read: `sph_core`'s
//! generates the typed validation from it, the extension's the Godot resources' exports, their
//! inspector tooltips and their conversions to and from the core's structs. This file uses no
//! other item of the crate, so that build scripts can include it.

/// What kind of value a parameter holds, which decides its Rust and Godot types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// An `f64`, range-checked (a `float` in Godot).
    Number,
    /// A `u32` in the core, range-checked (an `int` in Godot).
    Count,
    /// A `bool`.
    Flag,
    /// A vector of the dimension, whose components must be finite.
    Vector,
    /// One of an enum's values.
    Choice,
    /// An `i64` with no range (a seed).
    Integer,
    /// Checked by its owner, not by the table (a resource, a box).
    Other,
}

/// A parameter's unit and range in one dimension.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The unit as the tooltip and the inspector's suffix show it; empty when dimensionless.
    pub unit: &'static str,
    /// Smallest accepted value.
    pub min: f64,
    /// Largest accepted value.
    pub max: f64,
    /// The inspector's step.
    pub step: f64,
    /// The inspector's slider is exponential.
    pub exp: bool,
}

/// Shorthand for a [`Range`] with a linear slider.
pub const fn linear(unit: &'static str, min: f64, max: f64, step: f64) -> Range {
    Range {
        unit,
        min,
        max,
        step,
        exp: false,
    }
}

/// Shorthand for a [`Range`] with an exponential slider.
pub const fn exponential(unit: &'static str, min: f64, max: f64, step: f64) -> Range {
    Range {
        unit,
        min,
        max,
        step,
        exp: true,
    }
}

/// No range: vectors, flags and enums.
pub const NONE: Range = linear("", 0.0, 0.0, 0.0);

/// One parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Declaration {
    /// The field's name, the same in the core's struct and in Godot.
    pub name: &'static str,
    /// Its kind.
    pub kind: Kind,
    /// The inspector group it opens (empty: it stays in the group before it).
    pub group: &'static str,
    /// What it does and why one would change it; `{D}` reads `2D` or `3D`.
    pub doc: &'static str,
    /// Unit and range in 2D (pixels).
    pub d2: Range,
    /// Unit and range in 3D (metres).
    pub d3: Range,
}

impl Declaration {
    /// The unit and range in `dim` dimensions.
    pub const fn range(&self, dim: usize) -> Range {
        if dim == 2 {
            self.d2
        } else {
            self.d3
        }
    }
}

/// The physical parameters (`FluidParams` less the tank and the pointer, which are the node's),
/// in the inspector's order.
pub const FLUID_PARAMETERS: &[Declaration] = &[
    Declaration {
        name: "solver",
        kind: Kind::Choice,
        group: "Solver",
        doc: "The step: Forces (SPH with pressure and near pressure from an equation of state: accurate, \
              stiff water needs many small substeps) or PositionBased (Position Based Fluids: a few \
              constraint iterations per step keep the density near rest, stable at one or two steps per \
              60 Hz frame; ignores the pressure multipliers). Changes apply live.",
        d2: NONE,
        d3: NONE,
    },
    Declaration {
        name: "iterations",
        kind: Kind::Count,
        group: "",
        doc: "PositionBased: constraint iterations per step (with a max_density_error, the most a step \
              runs). More is stiffer and costs about two neighbour passes each.",
        d2: linear("", 1.0, 100.0, 1.0),
        d3: linear("", 1.0, 100.0, 1.0),
    },
    Declaration {
        name: "relaxation",
        kind: Kind::Number,
        group: "",
        doc: "PositionBased: softening of the density constraint, relative to a full neighbourhood's own \
              stiffness (1 is 1.25 times its sum of squared gradients). About 1 suits the Jacobi iterations, \
              which move both particles of a pair by both multipliers. Smaller is stiffer and jitters; larger \
              is softer: more compression, calmer splashes.",
        d2: exponential("", 0.01, 100.0, 0.01),
        d3: exponential("", 0.01, 100.0, 0.01),
    },
    Declaration {
        name: "max_density_error",
        kind: Kind::Number,
        group: "",
        doc: "PositionBased: the mean compression, as a fraction of the rest density (0.01 is 1%), at which \
              a step stops iterating; iterations is then the most a step runs. Deep water needs more \
              iterations to hold its height, shallow water fewer: the step spends what the scene needs. \
              0 runs every iteration.",
        d2: linear("", 0.0, 0.2, 0.001),
        d3: linear("", 0.0, 0.2, 0.001),
    },
    Declaration {
        name: "wall_fill",
        kind: Kind::Number,
        group: "",
        doc: "PositionBased: how much the tank's walls count as water at rest in the density constraint. \
              1 (the presets): water beside a wall or on the floor has a full neighbourhood and keeps its \
              volume. 0: the walls count as empty space, and the water near them is squeezed. Colliders \
              always count in full.",
        d2: linear("", 0.0, 1.0, 0.01),
        d3: linear("", 0.0, 1.0, 0.01),
    },
    Declaration {
        name: "smoothing_radius",
        kind: Kind::Number,
        group: "Fluid",
        doc: "Smoothing radius h: how far a particle feels its neighbours; also the spatial-hash cell \
              size. About 2 to 2.5 particle spacings. Larger is smoother and slower.",
        d2: linear("px", 1.0, 200.0, 0.01),
        d3: linear("m", 0.001, 10.0, 0.0001),
    },
    Declaration {
        name: "target_density",
        kind: Kind::Number,
        group: "",
        doc: "Rest density rho0 that the fluid keeps. With mass 1 it is about the number of particles per \
              unit of area (2D) or volume (3D) at particle_spacing; the presets use the kernel sum of the \
              spawn lattice.",
        d2: linear("mass/px²", 0.0, 10.0, 0.00001),
        d3: linear("mass/m³", 0.0, 1e9, 0.001),
    },
    Declaration {
        name: "particle_spacing",
        kind: Kind::Number,
        group: "",
        doc: "Particle spacing that the rest density assumes: a ParticleSpawner{D} with spacing 0 and \
              particle_count 0 spawns at it. Spawned much closer or further apart, the fluid starts \
              compressed (it explodes) or loose (it collapses). Changing it restarts a simulation whose \
              spawner spawns at it.",
        d2: linear("px", 0.01, 1000.0, 0.01),
        d3: linear("m", 0.0001, 10.0, 0.0001),
    },
    Declaration {
        name: "particle_mass",
        kind: Kind::Number,
        group: "",
        doc: "Mass of one particle, in fluid mass units (the presets use 1); scales density.",
        d2: exponential("mass", 0.001, 1000.0, 0.001),
        d3: exponential("mass", 0.000001, 1000.0, 0.000001),
    },
    Declaration {
        name: "gravity",
        kind: Kind::Vector,
        group: "",
        doc: "Gravity, before acceleration_scale. Godot's defaults are (0, 980) px/s² in 2D (y down) and \
              (0, -9.8, 0) m/s² in 3D (y up).",
        d2: linear("px/s²", 0.0, 0.0, 0.0),
        d3: linear("m/s²", 0.0, 0.0, 0.0),
    },
    Declaration {
        name: "acceleration_scale",
        kind: Kind::Number,
        group: "",
        doc: "Scales gravity and pressure in the velocity update (the seed preset's 0.0005 is water in slow \
              motion; 1 for real-time water).",
        d2: linear("", 0.0, 10.0, 0.00001),
        d3: linear("", 0.0, 10.0, 0.00001),
    },
    Declaration {
        name: "pressure_multiplier",
        kind: Kind::Number,
        group: "Pressure",
        doc: "Forces: pressure multiplier k (P = k (rho - rho0)): stiffness against compression; the sound \
              speed is sqrt(k rho0 / mass). Too low and the water compresses; too high needs a smaller \
              time step.",
        d2: linear("(px/s)² px² per mass", 0.0, 1e11, 1.0),
        d3: linear("(m/s)² m³ per mass", 0.0, 1e11, 0.000001),
    },
    Declaration {
        name: "near_pressure_multiplier",
        kind: Kind::Number,
        group: "",
        doc: "Forces: near-pressure multiplier (Pn = kn near_density): a short-range repulsion that keeps \
              particles from clumping.",
        d2: linear("(px/s)² px² per mass", 0.0, 1e11, 1.0),
        d3: linear("(m/s)² m³ per mass", 0.0, 1e11, 0.000001),
    },
    Declaration {
        name: "viscosity_strength",
        kind: Kind::Number,
        group: "Viscosity",
        doc: "Viscosity strength: how fast neighbours' velocities even out (relative velocities relax at \
              about strength * rho0 / mass per second). The term is explicit: past 2 / (time_step x the rest \
              lattice's fastest viscous mode) a step amplifies velocity differences instead of evening them \
              out, so a larger value is clamped to that limit with a warning (2D: about 9,600 px²/s at the \
              realtime preset's 1/120 s step, h 16 px and spacing 6.4 px, ten times that at water's 1/1200 s; \
              3D: about 0.0036 m³/s at realtime's).",
        d2: linear("px²/s", 0.0, 100000.0, 0.001),
        d3: linear("m³/s", 0.0, 100.0, 0.0000001),
    },
    Declaration {
        name: "collision_damping",
        kind: Kind::Number,
        group: "Bounds and colliders",
        doc: "Share of the speed kept when a particle bounces off the bounds or a collider (0 stops, 1 is \
              elastic).",
        d2: linear("", 0.0, 1.0, 0.01),
        d3: linear("", 0.0, 1.0, 0.01),
    },
    Declaration {
        name: "collision_friction",
        kind: Kind::Number,
        group: "",
        doc: "Share of the speed along a collider's surface lost at each contact (0 slips, 1 sticks). The \
              tank's walls have no friction.",
        d2: linear("", 0.0, 1.0, 0.01),
        d3: linear("", 0.0, 1.0, 0.01),
    },
    Declaration {
        name: "time_step",
        kind: Kind::Number,
        group: "Time",
        doc: "Length of one substep. Smaller is more stable and more costly.",
        d2: linear("s", 0.00001, 0.05, 0.00001),
        d3: linear("s", 0.00001, 0.05, 0.00001),
    },
    Declaration {
        name: "substeps",
        kind: Kind::Count,
        group: "",
        doc: "Substeps per physics frame in fixed mode: the simulated time per frame is substeps * \
              time_step, whatever the frame's length (deterministic).",
        d2: linear("", 1.0, 64.0, 1.0),
        d3: linear("", 1.0, 64.0, 1.0),
    },
    Declaration {
        name: "max_speed",
        kind: Kind::Number,
        group: "Stability",
        doc: "Speed limit: every velocity is clamped to this length each substep, so one bad step cannot \
              fling particles across the scene.",
        d2: linear("px/s", 1.0, 1000000.0, 1.0),
        d3: linear("m/s", 0.01, 10000.0, 0.01),
    },
    Declaration {
        name: "adaptive_substeps",
        kind: Kind::Flag,
        group: "",
        doc: "Adaptive mode: each frame covers its real length with the fewest substeps that keep dt <= \
              time_step, dt <= cfl_number * h / v_max and dt <= cfl_number * sqrt(h / a_max) (v_max and \
              a_max from a recent frame), at most max_substeps.",
        d2: NONE,
        d3: NONE,
    },
    Declaration {
        name: "cfl_number",
        kind: Kind::Number,
        group: "",
        doc: "Safety factor of the adaptive bounds (smaller is safer and slower).",
        d2: linear("", 0.01, 1.0, 0.01),
        d3: linear("", 0.01, 1.0, 0.01),
    },
    Declaration {
        name: "max_substeps",
        kind: Kind::Count,
        group: "",
        doc: "Most substeps an adaptive frame may take. Past it the frame simulates less time than it \
              lasted (the fluid slows down instead of exploding) and a warning says so.",
        d2: linear("", 1.0, 256.0, 1.0),
        d3: linear("", 1.0, 256.0, 1.0),
    },
];

/// A spawner's settings besides its regions (`SpawnerParams`), in the inspector's order.
pub const SPAWNER_PARAMETERS: &[Declaration] = &[
    Declaration {
        name: "particle_count",
        kind: Kind::Count,
        group: "",
        doc: "Total number of particles, shared between the regions by size. Used when spacing is 0; with \
              both 0, the particles are spawned at the parameters' particle_spacing.",
        d2: linear("", 0.0, 4194304.0, 1.0),
        d3: linear("", 0.0, 4194304.0, 1.0),
    },
    Declaration {
        name: "spacing",
        kind: Kind::Number,
        group: "",
        doc: "Grid spacing; above 0 it decides the count instead of particle_count. Leave it and \
              particle_count at 0 to spawn at the spacing that the parameters' rest density assumes \
              (FluidParameters{D}.particle_spacing).",
        d2: linear("px", 0.0, 1000.0, 0.01),
        d3: linear("m", 0.0, 10.0, 0.0001),
    },
    Declaration {
        name: "initial_velocity",
        kind: Kind::Vector,
        group: "",
        doc: "Velocity every particle starts with.",
        d2: linear("px/s", 0.0, 0.0, 0.0),
        d3: linear("m/s", 0.0, 0.0, 0.0),
    },
    Declaration {
        name: "jitter",
        kind: Kind::Number,
        group: "",
        doc: "Largest random offset from the grid point per axis.",
        d2: linear("px", 0.0, 1000.0, 0.01),
        d3: linear("m", 0.0, 10.0, 0.0001),
    },
    Declaration {
        name: "random_seed",
        kind: Kind::Integer,
        group: "",
        doc: "Seed of the jitter; the same seed reproduces the same particles.",
        d2: NONE,
        d3: NONE,
    },
];
