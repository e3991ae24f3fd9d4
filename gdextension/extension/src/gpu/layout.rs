//! The single source of truth for everything Rust and GLSL share: the parameter block, buffer
//! bindings and constants. `shaders/generated/layout.glsl` is written from these definitions
//! (a test fails while the committed file is stale; `UPDATE_GENERATED=1 cargo test` rewrites it),
//! and a test checks that the Rust field offsets equal GLSL's std430 offsets. The seed's 3D port
//! broke on exactly such a mismatch.

use sph_core::hash::HASH_PRIMES;
use sph_core::solver::{COINCIDENT_FRACTION, MAX_CORRECTION_FRACTION, MIN_DENSITY};
use sph_core::{Space, Space2};

/// Threads per compute workgroup in every pass.
pub const WORKGROUP_SIZE: u32 = 64;
/// Entries of the speed-colour lookup table sampled from the user's `Gradient`.
pub const GRADIENT_SAMPLES: u32 = 64;
/// Marks a hash-table cell that holds no particle.
pub const EMPTY_CELL: u32 = u32::MAX;
/// Floats per MultiMesh instance in Godot's 2D layout with colours: a 2x4 transform and RGBA.
pub const INSTANCE_FLOATS_2D: u32 = 12;
/// Most entries of a particle's neighbour list in 2D (the CPU twin's cap too).
pub const MAX_NEIGHBOURS_2D: u32 = Space2::MAX_NEIGHBOURS as u32;
/// Hash-table entries one workgroup of the prefix sum covers (`WORKGROUP_SIZE` threads with
/// `SCAN_ITEMS_PER_THREAD` entries each).
pub const SCAN_BLOCK: u32 = WORKGROUP_SIZE * SCAN_ITEMS_PER_THREAD;
/// Consecutive table entries each prefix-sum thread adds up serially.
pub const SCAN_ITEMS_PER_THREAD: u32 = 16;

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
    /// Everything a 2D pass reads about the simulation, uploaded once a frame (a CPU to GPU write,
    /// never a readback). Lengths are in the node's local units, times in seconds.
    pub struct SimParams2D {
        /// Gravity (units/s^2).
        pub gravity: [f32; 2],
        /// Lower corner of the tank.
        pub bounds_min: [f32; 2],
        /// Upper corner of the tank.
        pub bounds_max: [f32; 2],
        /// Where the user pushes or pulls.
        pub interaction_point: [f32; 2],
        /// Dense grid: the cell at the grid's lower corner (one cell outside the tank).
        pub grid_min: [i32; 2],
        /// Dense grid: its size in cells, or (0, 0) where it would not fit the hash table (the
        /// cells are then hashed).
        pub grid_size: [u32; 2],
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
        /// Force solver: the pressure is clamped to at least this (0 when negative pressure is
        /// clamped, else -f32::MAX).
        pub min_pressure: f32,
        /// Number of particles N.
        pub particle_count: u32,
        /// Workgroups of the prefix sum over the hash table: table size / `SCAN_BLOCK`, rounded up.
        pub scan_blocks: u32,
        /// Hash table size - 1 (the size is a power of two).
        pub table_mask: u32,
        /// Unused: rounds the size up to the struct's std430 alignment (8, its vec2s).
        pub padding: u32,
    }
}

/// Storage-buffer bindings of set 0, shared by every pass (a pass declares the ones it uses).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Binding {
    /// `SimParams2D`.
    Params = 0,
    /// Positions, by particle id.
    Positions,
    /// Velocities, by particle id.
    Velocities,
    /// Predicted positions, by particle id.
    Predicted,
    /// Velocities after the force pass (by particle id), or the position-based solver's
    /// velocities before viscosity (by slot).
    VelocitiesNext,
    /// `uvec4(hash key, arrival index within the key, cell x, cell y)`, by particle id.
    CellKeys,
    /// Particles per hash key.
    CellCount,
    /// First slot of each hash key's run in the neighbour-search order.
    CellStart,
    /// Per prefix-sum workgroup: its total, then (after the second scan) its offset.
    BlockTotals,
    /// Particle ids in arrival order within each key's run (before ordering by id).
    ArrivalIds,
    /// Predicted positions in neighbour-search order (sorted by cell, or by id in brute force).
    ViewPredicted,
    /// Velocities in neighbour-search order.
    ViewVelocities,
    /// Particle id of each slot of the neighbour-search order.
    ViewIds,
    /// The integer cell of each slot, as hashed (`ivec2`).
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
    /// `FrameStats`: rejected steps, the frame's largest speed and acceleration, and its
    /// neighbour-list overflows.
    Stats,
}

impl Binding {
    /// Every binding, in order.
    pub const ALL: [Binding; 22] = [
        Binding::Params,
        Binding::Positions,
        Binding::Velocities,
        Binding::Predicted,
        Binding::VelocitiesNext,
        Binding::CellKeys,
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
    ];

    fn glsl_name(self) -> String {
        let name = format!("{self:?}");
        let mut out = String::from("BINDING");
        for c in name.chars() {
            if c.is_uppercase() {
                out.push('_');
            }
            out.push(c.to_ascii_uppercase());
        }
        out
    }
}

/// The text of `shaders/generated/layout.glsl`.
pub fn generated_header() -> String {
    let mut s = String::from(
        "// Generated from gdextension/extension/src/gpu/layout.rs: do not edit.\n\
         // `UPDATE_GENERATED=1 cargo test` rewrites it; a test fails while it is stale.\n\
         #ifndef SPH_GENERATED_LAYOUT\n#define SPH_GENERATED_LAYOUT\n\n",
    );
    s.push_str(&format!("#define WORKGROUP_SIZE {WORKGROUP_SIZE}\n"));
    s.push_str(&format!("#define GRADIENT_SAMPLES {GRADIENT_SAMPLES}\n"));
    s.push_str(&format!("#define EMPTY_CELL 0x{EMPTY_CELL:X}u\n"));
    s.push_str(&format!("#define INSTANCE_FLOATS_2D {INSTANCE_FLOATS_2D}\n"));
    s.push_str(&format!("#define SCAN_ITEMS_PER_THREAD {SCAN_ITEMS_PER_THREAD}\n"));
    s.push_str(&format!("#define MAX_NEIGHBOURS {MAX_NEIGHBOURS_2D}u\n"));
    s.push_str(&format!("#define SCAN_BLOCK {SCAN_BLOCK}\n"));
    // The solver's guards, shared with the CPU reference.
    s.push_str(&format!("#define MIN_DENSITY {MIN_DENSITY:e}\n"));
    s.push_str(&format!("#define COINCIDENT_FRACTION {COINCIDENT_FRACTION:e}\n"));
    s.push_str(&format!(
        "#define MAX_CORRECTION_FRACTION {MAX_CORRECTION_FRACTION:e}\n"
    ));
    for (axis, prime) in ["X", "Y", "Z"].iter().zip(HASH_PRIMES) {
        s.push_str(&format!("#define HASH_PRIME_{axis} {prime}u\n"));
    }
    s.push('\n');
    for b in Binding::ALL {
        s.push_str(&format!("#define {} {}\n", b.glsl_name(), b as u32));
    }
    s.push('\n');
    s.push_str(&SimParams2D::glsl_declaration());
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

    #[test]
    fn rust_layout_equals_std430() {
        let fields = SimParams2D::fields();
        let rust: Vec<usize> = fields.iter().map(|f| f.offset).collect();
        assert_eq!(rust, std430_offsets(&fields));
        let max_align = fields.iter().map(|f| f.align).max().unwrap();
        assert_eq!(std::mem::size_of::<SimParams2D>() % max_align, 0);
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
    }
}
