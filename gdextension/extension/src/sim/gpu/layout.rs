//! The single source of truth for everything Rust and GLSL share: the fluid's parameter block,
//! buffer bindings and constants, and those of the 3D surface's passes. `shaders/generated/layout.glsl` is written from these definitions
//! (a test fails while the committed file is stale; `UPDATE_GENERATED=1 cargo test` rewrites it),
//! and a test checks that the Rust field offsets equal GLSL's std430 offsets. The seed's 3D port
//! broke on exactly such a mismatch.

use sph_core::collider::{COLLIDER_MARGIN_FRACTION, GRID_SHARE_STEP_FRACTION, MAX_SWEEP_STEPS, NORMAL_STEP_FRACTION};
use sph_core::field::{FIELD_CELL_WORDS, FIELD_SHARE_QUANTUM};
use sph_core::hash::HASH_PRIMES;
use sph_core::solver::{
    COINCIDENT_FRACTION, MAX_CORRECTION_FRACTION, MAX_PROJECTION_FRACTION, MIN_DENSITY, PAIR_OVERLAP_SHARE,
};
use sph_core::{
    Shape, Space, Space2, Space3, BALL_CURVATURES, MAX_COLLIDERS, MAX_COLLIDER_VERTICES, NO_BODY, WALL_SAMPLES,
};

/// Threads per compute workgroup in every pass.
pub const WORKGROUP_SIZE: u32 = 64;
/// Workgroups of `WORKGROUP_SIZE` threads needed to cover `count` invocations.
pub fn groups_for(count: u32) -> u32 {
    count.div_ceil(WORKGROUP_SIZE)
}
/// Entries of the speed-colour lookup table sampled from the user's `Gradient`.
pub const GRADIENT_SAMPLES: u32 = 64;
/// Floats per MultiMesh instance in Godot's layout with colours for `dim` dimensions: a 2x4 (2D)
/// or 3x4 (3D) transform, then RGBA, then the custom data ([`instance_custom_floats`]).
pub const fn instance_floats(dim: usize) -> u32 {
    dim as u32 * 4 + 4 + instance_custom_floats(dim)
}
/// Floats of a MultiMesh instance's custom data in `dim` dimensions: in 3D the particle's speed
/// (local units/s; the surface's foam reads it), its density over the rest density (the last
/// step's; 0 where none was measured yet: the surface's spray reads it), then two zeros; none in
/// 2D.
pub const fn instance_custom_floats(dim: usize) -> u32 {
    if dim == 3 {
        4
    } else {
        0
    }
}
/// Hash-table entries one workgroup of the prefix sum covers (`WORKGROUP_SIZE` threads with
/// `SCAN_ITEMS_PER_THREAD` entries each).
pub const SCAN_BLOCK: u32 = WORKGROUP_SIZE * SCAN_ITEMS_PER_THREAD;
/// Consecutive table entries each prefix-sum thread adds up serially.
pub const SCAN_ITEMS_PER_THREAD: u32 = 16;
/// Fixed-point channels each body's push is summed in: the impulse's three axes, the angular
/// impulse's, the touching particles' velocities' and the number of contacts (2D leaves its z
/// axes 0 but the angular one), each a 64-bit two's-complement sum in two words (low first),
/// so that integer atomics add it up exactly in any order.
pub const BODY_PUSH_CHANNELS: u32 = 10;
/// The push's fixed-point unit, as a fraction of `particle_mass * max_speed` (a particle's
/// largest impulse is two of those: 2^21 units, far inside an i32 per contribution); the
/// velocities' unit is this fraction of `max_speed`, the contacts' 1.
pub const PUSH_QUANTUM_FRACTION: f64 = 1.0 / 1048576.0;

/// Shapes one frame's removal pass tests (`FluidSimulation.remove_particles_in` calls beyond
/// it wait for the next frame).
pub const MAX_REMOVAL_SHAPES: u32 = 64;
/// The removal buffer's head: per entry of the frame's batch (its shapes, then its id ranges),
/// the particles it took (u32).
pub const REMOVAL_COUNTS_BYTES: usize = MAX_REMOVAL_SHAPES as usize * 4;
/// The removal buffer's id ranges after the counts: `[first, end)` as two u32 each, at most
/// `MAX_REMOVAL_SHAPES` less the batch's shapes.
pub const REMOVAL_RANGES_BYTES: usize = MAX_REMOVAL_SHAPES as usize * 8;

/// A GLSL type with its std430 alignment and size.
pub trait GlslType {
    /// The GLSL type name.
    const NAME: &'static str;
    /// std430 base alignment in bytes.
    const ALIGN: usize;
}

impl GlslType for f32 {
    const NAME: &'static str = "float";
    const ALIGN: usize = 4;
}
impl GlslType for u32 {
    const NAME: &'static str = "uint";
    const ALIGN: usize = 4;
}
impl GlslType for [f32; 2] {
    const NAME: &'static str = "vec2";
    const ALIGN: usize = 8;
}
impl GlslType for [i32; 2] {
    const NAME: &'static str = "ivec2";
    const ALIGN: usize = 8;
}
impl GlslType for [u32; 2] {
    const NAME: &'static str = "uvec2";
    const ALIGN: usize = 8;
}
impl GlslType for [f32; 4] {
    const NAME: &'static str = "vec4";
    const ALIGN: usize = 16;
}
impl GlslType for [i32; 4] {
    const NAME: &'static str = "ivec4";
    const ALIGN: usize = 16;
}
impl GlslType for [u32; 4] {
    const NAME: &'static str = "uvec4";
    const ALIGN: usize = 16;
}
impl GlslType for [[f32; 4]; 4] {
    const NAME: &'static str = "mat4";
    const ALIGN: usize = 16;
}

/// One field of a struct shared with GLSL.
#[derive(Clone, Copy, Debug)]
pub struct GpuField {
    /// Field name, the same in Rust and GLSL.
    pub name: &'static str,
    /// GLSL type name.
    pub glsl_type: &'static str,
    /// Byte offset in the Rust struct.
    pub offset: usize,
    /// std430 alignment of the GLSL type.
    pub align: usize,
    /// Size in bytes.
    pub size: usize,
}

/// A `#[repr(C)]` struct mirrored in GLSL.
pub trait GpuStruct: bytemuck::Pod {
    /// The GLSL struct name.
    const GLSL_NAME: &'static str;
    /// Fields in declaration order.
    fn fields() -> Vec<GpuField>;

    /// The GLSL declaration of the struct.
    fn glsl_declaration() -> String {
        let mut s = format!("struct {} {{\n", Self::GLSL_NAME);
        for f in Self::fields() {
            s.push_str(&format!("    {} {};\n", f.glsl_type, f.name));
        }
        s.push_str("};\n");
        s
    }
}

/// Declares a struct shared with GLSL: the Rust definition plus its field table.
macro_rules! gpu_struct {
    ($(#[$meta:meta])* pub struct $name:ident { $($(#[$fmeta:meta])* pub $field:ident : $ty:ty,)* }) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $name { $($(#[$fmeta])* pub $field: $ty,)* }

        impl GpuStruct for $name {
            const GLSL_NAME: &'static str = stringify!($name);
            fn fields() -> Vec<GpuField> {
                vec![$(GpuField {
                    name: stringify!($field),
                    glsl_type: <$ty as GlslType>::NAME,
                    offset: std::mem::offset_of!($name, $field),
                    align: <$ty as GlslType>::ALIGN,
                    size: std::mem::size_of::<$ty>(),
                },)*]
            }
        }
    };
}

gpu_struct! {
    /// Everything a pass reads about the simulation, uploaded once a frame (a CPU to GPU write,
    /// never a readback), the same block in 2D and 3D: vectors are `vec4`, of which a pass uses
    /// the dimension's components (the rest are 0). Lengths are in the node's local units, times
    /// in seconds.
    pub struct SimParams {
        /// Gravity (units/s^2).
        pub gravity: [f32; 4],
        /// Lower corner of the tank.
        pub bounds_min: [f32; 4],
        /// Upper corner of the tank.
        pub bounds_max: [f32; 4],
        /// Where the user pushes or pulls.
        pub interaction_point: [f32; 4],
        /// Dense grid: the cell at the grid's lower corner (one cell outside the tank).
        pub grid_min: [i32; 4],
        /// Dense grid: its size in cells (1 on the axes the dimension has not), or 0 where it
        /// would not fit the hash table (the cells are then hashed).
        pub grid_size: [u32; 4],
        /// Kernel support radius h, also the hash cell size.
        pub smoothing_radius: f32,
        /// Rest density.
        pub target_density: f32,
        /// Pressure stiffness (seed eq. 3).
        pub pressure_multiplier: f32,
        /// Near-pressure stiffness (seed eq. 4).
        pub near_pressure_multiplier: f32,
        /// Viscosity strength (seed eq. 8's 0.06).
        pub viscosity_strength: f32,
        /// Acceleration scale (seed eq. 8's 0.0005).
        pub acceleration_scale: f32,
        /// Mass of one particle.
        pub particle_mass: f32,
        /// Velocity kept on a wall bounce, 0..1.
        pub collision_damping: f32,
        /// Substep length.
        pub time_step: f32,
        /// Radius of the push/pull interaction.
        pub interaction_radius: f32,
        /// Interaction acceleration at its centre (0 = off, < 0 pushes).
        pub interaction_strength: f32,
        /// Drawn radius of a particle.
        pub particle_size: f32,
        /// Speed mapped to the end of the colour gradient.
        pub speed_range: f32,
        /// Every velocity is clamped to this length.
        pub max_speed: f32,
        /// Position-based solver: relaxation added to the constraint's denominator (units^-2).
        pub relaxation: f32,
        /// The particle budget N: slots allocated, and the thread count of the per-particle
        /// passes (the live count is in `PopulationBlock`, and after the sort `live_count()`).
        pub particle_count: u32,
        /// Workgroups of the prefix sum: `scanned_keys / SCAN_BLOCK`, rounded up.
        pub scan_blocks: u32,
        /// Hash table size - 1 (the size is a power of two).
        pub table_mask: u32,
        /// Colliders in the collider buffer (0: the collider code is compiled out).
        pub collider_count: u32,
        /// Fraction of the tangential speed lost at a collider contact, 0..1.
        pub collision_friction: f32,
        /// Position-based solver: how much the tank's walls count as fluid at rest, 0..1.
        pub wall_fill: f32,
        /// Keys the step counts, scans and clears: the dense grid's cells, or the whole table
        /// where the cells are hashed (a 16k tank's grid is a fifth of its table), and one key
        /// after them that removed particles get, so that they sort past the live ones.
        pub scanned_keys: u32,
        /// Position-based solver: the mean compression at which a step's iterations stop (0:
        /// every iteration runs).
        pub max_density_error: f32,
        /// 1: the tank's walls are an open edge (`FluidParams::open_bounds`): no wall, and a
        /// particle outside the bounds at a step's start is removed.
        pub open_bounds: u32,
        /// Colliders that are distance grids (0: the grid code is compiled out).
        pub grid_count: u32,
        /// Position-based solver: the distance below which a pair is pushed apart (units;
        /// `sph_core::solver::min_pair_distance`).
        pub min_pair_distance: f32,
        /// Unused.
        pub padding_2: u32,
        /// Unused.
        pub padding_3: u32,
    }
}

gpu_struct! {
    /// One collider in the fluid's frame (`sph_core::Collider` in f32), uploaded each frame
    /// that a body moved; its polygon vertices or hull planes are in the collider table,
    /// uploaded only when a shape changes.
    pub struct ColliderBlock {
        /// Where the shape's origin is; `w`: how far from it the shape reaches (infinite for a
        /// half space).
        pub centre: [f32; 4],
        /// 2D: `(cos, sin, 0, 0)`; 3D: a unit quaternion `(x, y, z, w)`.
        pub rotation: [f32; 4],
        /// The kind's numbers (`sph_core::Shape::extents`).
        pub extents: [f32; 4],
        /// The body's velocity (units/s).
        pub linear_velocity: [f32; 4],
        /// The body's angular velocity (rad/s; 2D in z).
        pub angular_velocity: [f32; 4],
        /// The body's centre of mass.
        pub centre_of_mass: [f32; 4],
        /// `sph_core::Shape::kind`.
        pub kind: u32,
        /// The shape's first entry in the collider table, or a distance grid's first value in
        /// the distance grids.
        pub first_entry: u32,
        /// Its number of entries.
        pub entry_count: u32,
        /// The body's push slot, or `NO_BODY`.
        pub body: u32,
        /// A distance grid's points per axis (`xyz`; z 1 in 2D); 0 for the other kinds.
        pub grid_size: [u32; 4],
    }
}

gpu_struct! {
    /// The statistics block the passes accumulate with atomics and the library reads back
    /// asynchronously, a few frames late (never a stall).
    pub struct FrameStatsBlock {
        /// Particle-substeps whose new state was not finite (kept, stopped and counted), since the
        /// start, modulo 2^32 (the library widens it to 64 bits from the readbacks).
        pub rejected: u32,
        /// The frame's largest speed, as `floatBitsToUint` (positive floats keep their order).
        pub max_speed_bits: u32,
        /// The frame's largest acceleration, as bits.
        pub max_acceleration_bits: u32,
        /// The frame's particle-substeps whose neighbours did not all fit their list.
        pub list_overflows: u32,
        /// Position-based solver with a `max_density_error`: the most corrections a substep of
        /// the frame ran.
        pub max_iterations: u32,
    }
}

gpu_struct! {
    /// The position-based step's stop under a `max_density_error`, decided on the device after
    /// each constraint pass (no readback). Its buffer holds after it one float per workgroup of
    /// the constraint pass: the sum of that workgroup's compressions.
    pub struct ConvergenceBlock {
        /// 1 once this step's mean compression was within the error: its later passes of the
        /// iteration skip their work (predict clears it).
        pub converged: u32,
        /// The corrections this step has run (predict clears it).
        pub iterations: u32,
        /// Unused.
        pub padding_1: u32,
        /// Unused.
        pub padding_2: u32,
    }
}

gpu_struct! {
    /// The field pass's push constant: the cells of `sph_core::FieldGrid` in f32.
    pub struct FieldPush {
        /// The tank's lower corner.
        pub origin: [f32; 4],
        /// A cell's edge on each axis.
        pub cell_size: [f32; 4],
        /// Cells on each axis (1 past the dimension's).
        pub dims: [u32; 4],
        /// The velocity sums' unit (`FIELD_VELOCITY_QUANTUM_FRACTION * max_speed`).
        pub velocity_quantum: f32,
        /// Unused.
        pub padding_0: u32,
        /// Unused.
        pub padding_1: u32,
        /// Unused.
        pub padding_2: u32,
    }
}

gpu_struct! {
    /// Which slots hold particles and what came and went (see `sph_core::population`): the
    /// passes keep it, the library reads it back asynchronously with the statistics. Counts since
    /// the start are modulo 2^32.
    pub struct PopulationBlock {
        /// Slots in use from the first on: the live particles after the last step, then the
        /// appended ones (it may pass the budget while appending: the passes read it capped).
        pub count: u32,
        /// Particles asked for since the start (appended or dropped).
        pub added: u32,
        /// Of those, the ones that found no slot in the budget.
        pub dropped: u32,
        /// Particles removed since the start.
        pub removed: u32,
    }
}

gpu_struct! {
    /// The push constant of the passes that add or remove particles.
    pub struct BatchBlock {
        /// New particles (append pass) or removal shapes (remove pass).
        pub count: u32,
        /// Append pass: the first new particle's id (the others follow in order).
        pub first_id: u32,
        /// Remove pass: the id ranges after the shapes.
        pub ranges: u32,
        /// Append pass: the first new particle's index in the appended buffer.
        pub first: u32,
        /// Append pass: a new particle closer than this to a live one is dropped (0: none is).
        pub apart: f32,
        /// Unused.
        pub padding_0: u32,
        /// Unused.
        pub padding_1: u32,
        /// Unused.
        pub padding_2: u32,
    }
}

gpu_struct! {
    /// What the 3D surface's passes read about a frame (`FluidSimulation3D.render_mode =
    /// SURFACE`), uploaded each frame it draws. Lengths are in view units.
    pub struct SurfaceParams {
        /// The particles' local space (the node's) to view space.
        pub local_to_view: [[f32; 4]; 4],
        /// The camera's projection.
        pub projection: [[f32; 4]; 4],
        /// Its inverse.
        pub inverse_projection: [[f32; 4]; 4],
        /// The fluid's resolution (px).
        pub size: [f32; 2],
        /// A particle's radius.
        pub radius: f32,
        /// Particles in the instance buffer.
        pub count: u32,
        /// The depth filter's Gaussian width on the surface (view units; its reach in pixels
        /// follows each pixel's depth).
        pub filter_sigma: f32,
        /// The filter's narrow range: neighbours further than this in depth from a pixel are
        /// another surface and do not count (view units).
        pub filter_range: f32,
        /// The speed (local units/s) where foam starts; it is full at twice that. 0: no foam.
        pub foam_speed: f32,
        /// The density over the rest density under which a particle is spray. 0: no spray.
        pub spray_density: f32,
    }
}

gpu_struct! {
    /// The 3D surface's smooth pass's push constant: which round of the filter it runs.
    pub struct SmoothRound {
        /// What it reads: 0 the splat's depth bits, 1 the first depth buffer, 2 the second; it
        /// writes the first, or the second when it reads the first.
        pub source: u32,
        /// The axis it filters along: 0 the rows, 1 the columns.
        pub axis: u32,
        /// Unused.
        pub padding_1: u32,
        /// Unused.
        pub padding_2: u32,
    }
}

/// Storage-buffer bindings of set 0, shared by every pass (a pass declares the ones it uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Binding {
    /// `SimParams`.
    Params = 0,
    /// Positions, by slot (the live particles packed at the front; a removed one is NaN until
    /// the next step packs it out).
    Positions,
    /// Velocities, by slot.
    Velocities,
    /// Predicted positions, by slot.
    Predicted,
    /// Velocities after the force pass or the position-based solver's correction, in
    /// neighbour-search order.
    VelocitiesNext,
    /// `uvec2(hash key, arrival index within the key)`, by slot.
    CellKeys,
    /// The integer cell of each particle, as hashed, by slot.
    Cells,
    /// Particles per hash key.
    CellCount,
    /// First slot of each hash key's run in the neighbour-search order.
    CellStart,
    /// Per prefix-sum workgroup: its total, then (after the second scan) its offset.
    BlockTotals,
    /// Slots in arrival order within each key's run (before ordering by id).
    ArrivalIds,
    /// Predicted positions in neighbour-search order (sorted by cell, each cell by id; the
    /// removed particles after the live ones).
    ViewPredicted,
    /// Velocities in neighbour-search order.
    ViewVelocities,
    /// Particle id of each slot of the neighbour-search order.
    ViewIds,
    /// The integer cell of each slot, as hashed.
    ViewCells,
    /// `vec2(density, near density)` in neighbour-search order (the position-based solver has
    /// no near density: 0).
    ViewDensities,
    /// Position-based solver: each slot's density-constraint multiplier (lambda).
    ViewLambdas,
    /// Position-based solver: the positions a correction pass writes (ping-pong with
    /// `ViewPredicted`).
    ViewCorrected,
    /// Each slot's neighbour list, entry-major (entry k of slot s at `k * N + s`): the slots
    /// found by the step's first neighbour pass, which its later passes walk.
    NeighbourLists,
    /// Entries in each slot's neighbour list.
    NeighbourCounts,
    /// The MultiMesh instance buffer.
    Instances,
    /// Speed-colour lookup table, `GRADIENT_SAMPLES` RGBA entries.
    Gradient,
    /// `FrameStatsBlock`.
    Stats,
    /// `ColliderBlock`s (`SimParams.collider_count` of them).
    Colliders,
    /// Polygon vertices (2D) and hull planes (3D) of the colliders, `vec4`s.
    ColliderTable,
    /// Per body slot, `BODY_PUSH_CHANNELS` 64-bit fixed-point sums of what the fluid gave it
    /// in the frame.
    BodyPushes,
    /// `sph_core::ball_fraction_table` in f32, whose first row is the plane's
    /// `wall_fraction_table` (the tank's walls read it too). A buffer, not a constant array: a
    /// constant array indexed per particle makes the passes that read it markedly slower.
    BallFraction,
    /// `ConvergenceBlock`, then the constraint pass's per-workgroup compression sums.
    Convergence,
    /// The gameplay field's sums, `FIELD_CELL_WORDS` i32 per cell (`sph_core::field`).
    Field,
    /// Each particle's id, by slot: it stays with the particle while slots change.
    Ids,
    /// The positions at the step's start in neighbour-search order (the step writes the new
    /// state by slot of this order, which packs out the removed).
    ViewPositions,
    /// `PopulationBlock`.
    Population,
    /// The append pass's new particles: position then velocity, each a stored vector.
    Appended,
    /// The remove pass's counts, one u32 per entry (`MAX_REMOVAL_SHAPES`: its shapes, then its
    /// id ranges), then the id ranges (`uvec2` each, as many), then its shapes, `ColliderBlock`s
    /// (as many).
    Removals,
    /// The colliders' distance grids' values, f32, one grid after another.
    DistanceGrids,
}

impl Binding {
    /// Every binding, in order.
    pub const ALL: [Binding; 35] = [
        Binding::Params,
        Binding::Positions,
        Binding::Velocities,
        Binding::Predicted,
        Binding::VelocitiesNext,
        Binding::CellKeys,
        Binding::Cells,
        Binding::CellCount,
        Binding::CellStart,
        Binding::BlockTotals,
        Binding::ArrivalIds,
        Binding::ViewPredicted,
        Binding::ViewVelocities,
        Binding::ViewIds,
        Binding::ViewCells,
        Binding::ViewDensities,
        Binding::ViewLambdas,
        Binding::ViewCorrected,
        Binding::NeighbourLists,
        Binding::NeighbourCounts,
        Binding::Instances,
        Binding::Gradient,
        Binding::Stats,
        Binding::Colliders,
        Binding::ColliderTable,
        Binding::BodyPushes,
        Binding::BallFraction,
        Binding::Convergence,
        Binding::Field,
        Binding::Ids,
        Binding::ViewPositions,
        Binding::Population,
        Binding::Appended,
        Binding::Removals,
        Binding::DistanceGrids,
    ];

    fn glsl_name(self) -> String {
        constant_name("BINDING", &format!("{self:?}"))
    }
}

/// Bindings of set 0 of the 3D surface's passes (a pass declares the ones it uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum SurfaceBinding {
    /// `SurfaceParams`.
    Params = 0,
    /// Per pixel, the nearest sphere's front as `~floatBitsToUint(view depth)` (0: no fluid).
    DepthBits,
    /// Per pixel, the summed chord lengths through the spheres (fixed point).
    Thickness,
    /// Per pixel, the speed colours' RGB sums and the foam's, weighted by chord.
    ColourSums,
    /// Per pixel, the first smoothing round's view depth (0: no fluid) and thickness.
    DepthA,
    /// Per pixel, the second round's.
    DepthB,
    /// The MultiMesh instance buffer the simulation writes.
    Instances,
    /// The resolved RGBA32F image the composite material shows.
    Image,
    /// The resolved RGBA16F image of view-space normals (and 1 where there is fluid).
    Normals,
}

impl SurfaceBinding {
    /// Every binding, in order.
    pub const ALL: [SurfaceBinding; 9] = [
        SurfaceBinding::Params,
        SurfaceBinding::DepthBits,
        SurfaceBinding::Thickness,
        SurfaceBinding::ColourSums,
        SurfaceBinding::DepthA,
        SurfaceBinding::DepthB,
        SurfaceBinding::Instances,
        SurfaceBinding::Image,
        SurfaceBinding::Normals,
    ];

    fn glsl_name(self) -> String {
        constant_name("SURFACE_BINDING", &format!("{self:?}"))
    }
}

/// A CamelCase name as an upper-case GLSL constant after `prefix`: `BINDING_VIEW_PREDICTED`.
fn constant_name(prefix: &str, name: &str) -> String {
    let mut out = String::from(prefix);
    for c in name.chars() {
        if c.is_uppercase() {
            out.push('_');
        }
        out.push(c.to_ascii_uppercase());
    }
    out
}

/// The constants of one dimension, for the generated header's `#if DIM == ...` branch.
fn dimension_constants<S: Space>() -> String {
    let mut s = format!("#if DIM == {}\n", S::DIM);
    s.push_str(&format!("#define INSTANCE_FLOATS {}u\n", instance_floats(S::DIM)));
    s.push_str(&format!(
        "#define INSTANCE_CUSTOM_FLOATS {}u\n",
        instance_custom_floats(S::DIM)
    ));
    s.push_str(&format!("#define MAX_NEIGHBOURS {}u\n", S::MAX_NEIGHBOURS));
    s.push_str(&format!("#define MAX_VISITED {}u\n", S::MAX_VISITED));
    // The kernels' normalisations, the CPU reference's own constants.
    s.push_str(&format!("#define SPIKY2_NORM {:?}\n", S::SPIKY2_NORM as f32));
    s.push_str(&format!("#define SPIKY3_NORM {:?}\n", S::SPIKY3_NORM as f32));
    s.push_str(&format!("#define POLY6_NORM {:?}\n", S::POLY6_NORM as f32));
    s.push_str("#endif\n");
    s
}

/// The text of `shaders/generated/layout.glsl` (included after the pass has set `DIM`).
pub fn generated_header() -> String {
    let mut s = String::from(
        "// Generated from gdextension/extension/src/sim/gpu/layout.rs: do not edit.\n\
         // `UPDATE_GENERATED=1 cargo test` rewrites it; a test fails while it is stale.\n\
         #ifndef SPH_GENERATED_LAYOUT\n#define SPH_GENERATED_LAYOUT\n\n",
    );
    s.push_str(&format!("#define WORKGROUP_SIZE {WORKGROUP_SIZE}\n"));
    s.push_str(&format!("#define GRADIENT_SAMPLES {GRADIENT_SAMPLES}\n"));
    s.push_str(&format!("#define SCAN_ITEMS_PER_THREAD {SCAN_ITEMS_PER_THREAD}\n"));
    s.push_str(&format!("#define SCAN_BLOCK {SCAN_BLOCK}\n"));
    s.push_str(&format!("#define MAX_REMOVAL_SHAPES {MAX_REMOVAL_SHAPES}u\n"));
    // The solver's guards, shared with the CPU reference.
    s.push_str(&format!("#define MIN_DENSITY {MIN_DENSITY:e}\n"));
    s.push_str(&format!("#define COINCIDENT_FRACTION {COINCIDENT_FRACTION:e}\n"));
    s.push_str(&format!(
        "#define MAX_CORRECTION_FRACTION {MAX_CORRECTION_FRACTION:e}\n"
    ));
    s.push_str(&format!(
        "#define MAX_PROJECTION_FRACTION {MAX_PROJECTION_FRACTION:e}\n"
    ));
    s.push_str(&format!("#define PAIR_OVERLAP_SHARE {PAIR_OVERLAP_SHARE:e}\n"));
    // The colliders' constants, shared with the CPU reference.
    s.push_str(&format!("#define MAX_COLLIDERS {MAX_COLLIDERS}u\n"));
    s.push_str(&format!("#define MAX_COLLIDER_ENTRIES {MAX_COLLIDER_VERTICES}u\n"));
    s.push_str(&format!(
        "#define COLLIDER_MARGIN_FRACTION {COLLIDER_MARGIN_FRACTION:e}\n"
    ));
    s.push_str(&format!("#define NORMAL_STEP_FRACTION {NORMAL_STEP_FRACTION:e}\n"));
    s.push_str(&format!(
        "#define GRID_SHARE_STEP_FRACTION {GRID_SHARE_STEP_FRACTION:e}\n"
    ));
    s.push_str(&format!("#define MAX_SWEEP_STEPS {MAX_SWEEP_STEPS}\n"));
    s.push_str(&format!("#define NO_BODY {NO_BODY}u\n"));
    s.push_str(&format!("#define WALL_SAMPLES {WALL_SAMPLES}\n"));
    s.push_str(&format!("#define BALL_CURVATURES {BALL_CURVATURES}\n"));
    s.push_str(&format!("#define BODY_PUSH_CHANNELS {BODY_PUSH_CHANNELS}u\n"));
    s.push_str(&format!("#define PUSH_QUANTUM_FRACTION {PUSH_QUANTUM_FRACTION:e}\n"));
    s.push_str(&format!("#define FIELD_CELL_WORDS {FIELD_CELL_WORDS}u\n"));
    s.push_str(&format!("#define FIELD_SHARE_QUANTUM {FIELD_SHARE_QUANTUM:e}\n"));
    for (kind, name) in Shape::<Space2>::KIND_NAMES.iter().enumerate() {
        s.push_str(&format!("#define SHAPE_{name} {kind}u\n"));
    }
    for (axis, prime) in ["X", "Y", "Z"].iter().zip(HASH_PRIMES) {
        s.push_str(&format!("#define HASH_PRIME_{axis} {prime}u\n"));
    }
    s.push('\n');
    s.push_str(&dimension_constants::<Space2>());
    s.push_str(&dimension_constants::<Space3>());
    s.push('\n');
    for b in Binding::ALL {
        s.push_str(&format!("#define {} {}\n", b.glsl_name(), b as u32));
    }
    for b in SurfaceBinding::ALL {
        s.push_str(&format!("#define {} {}\n", b.glsl_name(), b as u32));
    }
    s.push('\n');
    s.push_str(&SimParams::glsl_declaration());
    s.push('\n');
    s.push_str(&FrameStatsBlock::glsl_declaration());
    s.push_str(&ConvergenceBlock::glsl_declaration());
    s.push('\n');
    s.push_str(&PopulationBlock::glsl_declaration());
    s.push('\n');
    s.push_str(&BatchBlock::glsl_declaration());
    s.push('\n');
    s.push_str(&ColliderBlock::glsl_declaration());
    s.push('\n');
    s.push_str(&FieldPush::glsl_declaration());
    s.push('\n');
    s.push_str(&SurfaceParams::glsl_declaration());
    s.push_str(&SmoothRound::glsl_declaration());
    s.push_str("\n#endif\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn std430_offsets(fields: &[GpuField]) -> Vec<usize> {
        let mut offset: usize = 0;
        fields
            .iter()
            .map(|f| {
                offset = offset.div_ceil(f.align) * f.align;
                let at = offset;
                offset += f.size;
                at
            })
            .collect()
    }

    fn assert_std430<T: GpuStruct>() {
        let fields = T::fields();
        let rust: Vec<usize> = fields.iter().map(|f| f.offset).collect();
        assert_eq!(rust, std430_offsets(&fields), "{}", T::GLSL_NAME);
        let max_align = fields.iter().map(|f| f.align).max().unwrap();
        assert_eq!(std::mem::size_of::<T>() % max_align, 0, "{}", T::GLSL_NAME);
    }

    /// Both dimensions read the one parameter block (their vectors are `vec4`s), and the
    /// statistics block.
    #[test]
    fn rust_layout_equals_std430() {
        assert_std430::<SimParams>();
        assert_std430::<FrameStatsBlock>();
        assert_std430::<ConvergenceBlock>();
        assert_std430::<ColliderBlock>();
        assert_std430::<FieldPush>();
        assert_std430::<PopulationBlock>();
        assert_std430::<BatchBlock>();
        assert!(SimParams::fields()
            .iter()
            .all(|f| f.glsl_type != "vec3" && f.glsl_type != "ivec3"));
    }

    /// The 3D surface's block: three matrices, then the frame's numbers after them.
    #[test]
    fn surface_layout_equals_std430() {
        assert_std430::<SurfaceParams>();
        assert_std430::<SmoothRound>();
        let offset = |name| SurfaceParams::fields().iter().find(|f| f.name == name).unwrap().offset;
        assert_eq!((offset("size"), offset("filter_range")), (192, 212));
    }

    #[test]
    fn generated_header_is_current() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shaders/generated/layout.glsl");
        let want = generated_header();
        if std::env::var_os("UPDATE_GENERATED").is_some() {
            std::fs::write(path, &want).unwrap();
        }
        let have = std::fs::read_to_string(path).unwrap_or_default();
        assert!(have == want, "{path} is stale: run `UPDATE_GENERATED=1 cargo test`");
    }

    #[test]
    fn binding_names() {
        assert_eq!(Binding::ViewPredicted.glsl_name(), "BINDING_VIEW_PREDICTED");
        assert!(Binding::ALL.iter().enumerate().all(|(i, b)| *b as usize == i));
        assert_eq!(SurfaceBinding::DepthBits.glsl_name(), "SURFACE_BINDING_DEPTH_BITS");
        assert!(SurfaceBinding::ALL.iter().enumerate().all(|(i, b)| *b as usize == i));
    }
}
