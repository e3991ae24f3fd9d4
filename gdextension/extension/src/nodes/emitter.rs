//! `FluidEmitter2D` / `FluidEmitter3D`: nozzles below a fluid node that pour particles into it
//! (`sph_core::emitter` places them). The fluid node runs its emitters before each frame's
//! steps ([`emit`]), written once over the dimension: it reads each nozzle in its own frame,
//! checks the emitter's values (each bad one warned about once, naming the property), asks the
//! gameplay field whether the water ahead of the nozzle moves away, and shares the budget's room
//! between the emitters, which wait, with one warning, while it is full.

use glam::{DVec2, DVec3};
use godot::classes::{INode2D, INode3D, Node2D, Node3D};
use godot::prelude::*;
use sph_core::field::SUBMERGED_FILL;
use sph_core::{Flow, FluidField, Hold, Jet, Nozzle, Space, Space2, Space3};

use super::convert::GodotVector;
use super::core::{FluidNode, NodeSettings};
use super::members::below;
use crate::sim::driver::Warning;

/// The group every emitter joins, so that a fluid node finds its own without a walk of the tree.
pub const EMITTER_GROUP: &str = "sph_fluid_emitters";

/// The share of the jet's speed under which the water ahead of a nozzle counts as not moving
/// away (with a fill of at least `SUBMERGED_FILL` there): the nozzle is blocked.
const BLOCKED_SPEED_FRACTION: f64 = 0.5;

/// An emitter's values in the fluid's frame, as the node holds them (not yet checked).
pub struct NozzleInput<S: Space> {
    /// The node, for the warnings' keys.
    pub id: InstanceId,
    /// `FluidEmitter2D 'Hose'`, for messages.
    pub label: String,
    /// The nozzle's centre.
    pub centre: S::Vector,
    /// The jet's direction (unit length).
    pub direction: S::Vector,
    /// Unit axes across the jet, perpendicular to it and to each other.
    pub across: Vec<S::Vector>,
    /// Half the width (2D) or the radius (3D), in the fluid's units.
    pub half_width: f64,
    /// The property that sets `half_width`: `width` or `radius`.
    pub width_name: &'static str,
    /// Particles per second.
    pub rate: f64,
    /// Units per second.
    pub speed: f64,
    /// Whether the rate runs (bursts run regardless).
    pub enabled: bool,
    /// Seconds of simulated time a particle lives (0: until something removes it).
    pub lifetime: f64,
}

/// What an emitter keeps between frames.
#[derive(Default)]
pub struct EmitterState {
    jet: Jet,
    emitted: u64,
    hold: Hold,
}

/// An emitter below a fluid node, as that node sees it.
pub trait Emitter<S: Space> {
    /// Its values in the fluid's frame.
    fn input(&self) -> NozzleInput<S>;
    /// Runs `f` on its state.
    fn with_state(&mut self, f: &mut dyn FnMut(&mut EmitterState));
}

/// A value of `name` that must be a finite number of at least 0 (`what` says what the emitter
/// then does), or the warning for it.
fn non_negative(label: &str, name: &str, value: f64, what: &str) -> Result<f64, String> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(format!("{label}.{name} = {value} is not a finite number >= 0: {what}"))
    }
}

/// Whether the water ahead of `nozzle` (the field's, two or three frames old on the GPU) lets a
/// new layer in: not where the field is not there yet, nor where it is full and slower than
/// half the jet.
fn open<S: Space>(field: Option<&FluidField<S>>, nozzle: &Nozzle<S>, speed: f64, spacing: f64) -> bool {
    let Some(field) = field else {
        return false;
    };
    let ahead = nozzle.centre + nozzle.direction * spacing;
    let moving = S::dot(field.sample_velocity(ahead), nozzle.direction) >= BLOCKED_SPEED_FRACTION * speed;
    field.sample_fill(ahead) < SUBMERGED_FILL || moving
}

/// Runs the emitters below `node` for a frame of `dt` seconds: their particles are appended
/// before the frame's steps.
pub fn emit<N: FluidNode>(node: &mut N, s: &NodeSettings<N::Space>, dt: f64) {
    let mut emitters = node.emitters();
    if emitters.is_empty() {
        return;
    }
    let p = s.sim.params;
    let class = node.core().names().node;
    let core = node.core_mut();
    // The field tells whether a nozzle is blocked: it is built while there are emitters.
    core.field_demand.ask();
    let Some(backend) = core.driver.backend() else {
        return;
    };
    let field = backend.field();
    let mut room = backend.room();
    let capacity = backend.capacity();
    let spacing = p.particle_spacing;
    let (lo, hi) = (p.bounds_min, p.bounds_max);
    let inside = |x: <N::Space as Space>::Vector| (0..N::Space::DIM).all(|a| x[a] >= lo[a] && x[a] <= hi[a]);
    let mut batches = Vec::new();
    let mut full = false;
    let mut warnings = Vec::new();
    for emitter in &mut emitters {
        let input = emitter.input();
        let label = &input.label;
        let mut check = |kind: &'static str, result: Result<f64, String>, fallback: f64| {
            result.unwrap_or_else(|message| {
                warnings.push((Warning::Emitter(input.id, kind), message));
                fallback
            })
        };
        let rate = check("rate", non_negative(label, "rate", input.rate, "it emits nothing"), 0.0);
        let speed = check(
            "speed",
            non_negative(label, "speed", input.speed, "it emits nothing"),
            0.0,
        );
        let half_width = check(
            input.width_name,
            match input.half_width {
                w if w.is_finite() && w > 0.0 => Ok(w),
                w => Err(format!(
                    "{label}.{} = {} is not a finite number > 0: the nozzle emits one particle per layer",
                    input.width_name,
                    2.0 * w
                )),
            },
            0.0,
        );
        let lifetime = check(
            "lifetime",
            non_negative(label, "lifetime", input.lifetime, "its particles stay"),
            0.0,
        );
        let unit = <N::Space as Space>::dot(input.direction, input.direction);
        if (unit - 1.0).abs() >= 1e-6 || unit.is_nan() {
            let message = format!("{label} has no direction (its scale along the jet is 0): it emits nothing");
            warnings.push((Warning::Emitter(input.id, "scale"), message));
            continue;
        }
        if !inside(input.centre) {
            let message = format!(
                "{label} is outside {class}'s bounds (at {:?} in its frame): it emits nothing",
                input.centre
            );
            warnings.push((Warning::Emitter(input.id, "position"), message));
            continue;
        }
        let nozzle = Nozzle::new(input.centre, input.direction, &input.across, half_width, spacing);
        let most = nozzle.max_rate(speed, spacing);
        if rate > most {
            let message = format!(
                "{label}.rate = {rate} is more than the nozzle passes at this speed and width \
                 ({most:.1} particles/s: a layer of {} every {spacing} units of travel): it emits {most:.1}/s",
                nozzle.layer_len()
            );
            warnings.push((Warning::Emitter(input.id, "rate"), message));
        }
        let flow = Flow {
            rate: if input.enabled { rate } else { 0.0 },
            speed,
            spacing,
            open: open(field.as_deref(), &nozzle, speed, spacing),
            room,
        };
        emitter.with_state(&mut |state| {
            let out = state.jet.advance(&nozzle, flow, dt, inside);
            state.emitted += out.positions.len() as u64;
            state.hold = out.hold;
            full |= out.hold == Hold::Full;
            room -= out.positions.len();
            if !out.positions.is_empty() {
                batches.push((out.positions.clone(), out.velocities.clone(), lifetime));
            }
        });
    }
    if full {
        let message = format!(
            "{class} '{}': the particle budget (max_particles = {}) is full: its emitters wait until \
             particles leave",
            node.name(),
            capacity
        );
        warnings.push((Warning::BudgetFull, message));
    }
    let core = node.core_mut();
    for (kind, message) in warnings {
        core.driver.warn_once(kind, message);
    }
    for (positions, velocities, lifetime) in batches {
        // The nozzle keeps its particles off the water itself (the field's rule above).
        core.driver.add_particles(&positions, &velocities, lifetime, 0.0);
    }
}

/// An emitter's place in the fluid's frame: where its nozzle is.
pub trait NozzleFrame<S: Space> {
    /// The nozzle's centre, the jet's direction (unit), the unit axes across it, and the
    /// emitter's scale across the jet.
    fn nozzle(&self) -> (S::Vector, S::Vector, Vec<S::Vector>, f64);
}

impl NozzleFrame<Space2> for Transform2D {
    /// Along local +x, across local y.
    fn nozzle(&self) -> (DVec2, DVec2, Vec<DVec2>, f64) {
        let direction = self.a.normalized().to_core();
        let across = DVec2::new(-direction.y, direction.x);
        (self.origin.to_core(), direction, vec![across], self.b.length() as f64)
    }
}

impl NozzleFrame<Space3> for Transform3D {
    /// Along local -z, across the local xy plane.
    fn nozzle(&self) -> (DVec3, DVec3, Vec<DVec3>, f64) {
        let direction = (-self.basis.col_c()).normalized().to_core();
        let x = self.basis.col_a().to_core();
        let side = (x - direction * x.dot(direction)).normalize_or(direction.any_orthonormal_vector());
        (
            self.origin.to_core(),
            direction,
            vec![side, direction.cross(side)],
            x.length(),
        )
    }
}

/// An emitter node with its frame to the fluid's, for one frame.
pub struct Bound<T: GodotClass, F> {
    node: Gd<T>,
    to_fluid: F,
}

/// One emitter class `$class` (a `$base`, interface `$iface`) of the fluid `$fluid` (found by
/// `$finder`), with the nozzle's size in `$width` (its half is `$half` of it).
macro_rules! emitter_node {
    ($class:ident, $base:ident, $iface:ident, $fluid:ident, $finder:ident, $space:ty, $transform:ident, $unit:literal, $direction:literal,
     $width:ident, $half:literal, $width_doc:literal, $width_default:literal, $rate_default:literal, $speed_default:literal) => {
        #[doc = concat!("A nozzle that pours particles into the ", stringify!($fluid), " above it in the tree, along its local ", $direction, ". They enter at the fluid's particle_spacing, in layers that move with the jet, so they never land inside water already there; the nozzle waits while the water ahead of it does not move away (a full tank), and every emitter waits, with one warning, while the particle budget (max_particles) is full.")]
        #[derive(GodotClass)]
        #[class(init, base = $base)]
        pub struct $class {
            /// Particles per second (0 or more; at most what the nozzle passes, a layer across its
            /// width every particle_spacing of travel: a warning says when it is capped).
            #[export(range = (0.0, 100000.0, or_greater))]
            #[init(val = $rate_default)]
            rate: f64,
            #[doc = concat!("The jet's speed (", $unit, "/s, 0 or more).")]
            #[export(range = (0.0, 10000.0, or_greater))]
            #[init(val = $speed_default)]
            speed: f64,
            #[doc = $width_doc]
            #[export(range = (0.0, 10000.0, or_greater))]
            #[init(val = $width_default)]
            $width: f64,
            /// Emits at `rate` (off: only `emit()`'s bursts).
            #[export]
            #[init(val = true)]
            enabled: bool,
            /// Seconds of simulated time each particle lives, for spray or rain that vanishes
            /// (0 or more; 0: it stays until a drain, a removal or an open edge takes it). They
            /// leave at the start of the first frame after their time, counted in the fluid's
            /// get_particle_counts()["expired"].
            #[export(range = (0.0, 3600.0, 0.01, or_greater, suffix = "s"))]
            #[init(val = 0.0)]
            lifetime: f64,
            state: EmitterState,
            base: Base<$base>,
        }

        #[godot_api]
        impl $iface for $class {
            fn enter_tree(&mut self) {
                self.base_mut().add_to_group(EMITTER_GROUP);
            }
        }

        #[godot_api]
        impl $class {
            /// Emits `count` more particles, in the coming layers as the nozzle lets them in
            /// (with `enabled` off too).
            #[func]
            fn emit(&mut self, count: i32) {
                match u64::try_from(count) {
                    Ok(n) => self.state.jet.burst(n),
                    Err(_) => godot_warn!(
                        "{} '{}'.emit: count = {count} is negative: nothing is emitted",
                        stringify!($class),
                        self.base().get_name()
                    ),
                }
            }

            /// Particles this emitter has placed since it entered the scene.
            #[func]
            fn get_emitted_count(&self) -> i64 {
                self.state.emitted as i64
            }

            /// Why the emitter placed fewer particles than asked for in its last frame:
            /// `"blocked"` (the water ahead of the nozzle does not move away, or the fluid's
            /// field has not arrived yet), `"full"` (the particle budget), or `""`.
            #[func]
            fn get_waiting_reason(&self) -> GString {
                match self.state.hold {
                    Hold::None => "",
                    Hold::Blocked => "blocked",
                    Hold::Full => "full",
                }
                .into()
            }
        }

        impl Emitter<$space> for Bound<$class, $transform> {
            fn input(&self) -> NozzleInput<$space> {
                let e = self.node.bind();
                let (centre, direction, across, scale) = self.to_fluid.nozzle();
                NozzleInput {
                    id: self.node.instance_id(),
                    label: format!("{} '{}'", stringify!($class), self.node.get_name()),
                    centre,
                    direction,
                    across,
                    half_width: $half * e.$width * scale,
                    width_name: stringify!($width),
                    rate: e.rate,
                    speed: e.speed,
                    enabled: e.enabled,
                    lifetime: e.lifetime,
                }
            }

            fn with_state(&mut self, f: &mut dyn FnMut(&mut EmitterState)) {
                f(&mut self.node.bind_mut().state);
            }
        }

        /// The emitters of `fluid`, in its frame.
        pub fn $finder(fluid: &Gd<$base>) -> Vec<Box<dyn Emitter<$space>>> {
            let to_fluid = fluid.get_global_transform().affine_inverse();
            below::<$class>(&fluid.clone().upcast(), EMITTER_GROUP, stringify!($fluid))
                .into_iter()
                .map(|node| {
                    let to_fluid = to_fluid * node.get_global_transform();
                    Box::new(Bound { node, to_fluid }) as Box<dyn Emitter<$space>>
                })
                .collect()
        }
    };
}

emitter_node!(
    FluidEmitter2D,
    Node2D,
    INode2D,
    FluidSimulation2D,
    emitters_2d,
    Space2,
    Transform2D,
    "px",
    "+x",
    width,
    0.5,
    "The nozzle's width across the jet (px, more than 0; below one particle_spacing, a single file).",
    24.0,
    300.0,
    200.0
);
emitter_node!(
    FluidEmitter3D,
    Node3D,
    INode3D,
    FluidSimulation3D,
    emitters_3d,
    Space3,
    Transform3D,
    "m",
    "-z",
    radius,
    1.0,
    "The nozzle's radius across the jet (m, more than 0; below half a particle_spacing, a single file).",
    0.05,
    2000.0,
    1.0
);
