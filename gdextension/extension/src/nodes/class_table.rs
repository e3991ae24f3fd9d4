//! The declaration of the classes a user sees, besides the physical parameters
//! (`sph_core::params::table`): each class's doc and each node property's Godot type, default
//! and inspector hint in 2D and in 3D. The build script generates the six classes' exports,
//! setters, defaults and conversions from it and from the parameter table; the node validates
//! its numbers against the ranges here. This file names only the parameter table's types, so
//! that the build script can include it.

use super::{exponential, linear, Declaration, Kind, NONE};

/// One property of the fluid nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Property {
    /// Name, kind, group, the doc shared by both nodes, and the ranges.
    pub decl: Declaration,
    /// The Rust type of the field in 2D and in 3D; empty where the node has no such property.
    pub types: [&'static str; 2],
    /// The default, as a Rust expression, in 2D and in 3D.
    pub defaults: [&'static str; 2],
    /// The `#[export]` key in 2D and 3D when it is not a range (`flags_2d_physics`); empty for
    /// none or a range.
    pub hints: [&'static str; 2],
    /// What the doc adds in 2D and in 3D.
    pub notes: [&'static str; 2],
}

/// A property of both nodes.
const fn shared(decl: Declaration, types: [&'static str; 2], defaults: [&'static str; 2]) -> Property {
    Property {
        decl,
        types,
        defaults,
        hints: ["", ""],
        notes: ["", ""],
    }
}

/// A declaration with no range.
const fn plain(name: &'static str, kind: Kind, group: &'static str, doc: &'static str) -> Declaration {
    Declaration {
        name,
        kind,
        group,
        doc,
        d2: NONE,
        d3: NONE,
    }
}

/// The docs of the generated classes, by class name; `{D}` reads `2D` or `3D`.
#[allow(dead_code)] // Read by the build script only.
pub const CLASS_DOCS: &[(&str, &str)] = &[
    (
        "FluidParameters",
        "The physical parameters of a {D} fluid, as a resource, so that presets can be saved as .tres and \
         shared between scenes. Lengths are in the node's local units (pixels at scale 1 in 2D, y down; \
         metres in 3D, y up), times in seconds, mass in fluid mass units (the presets use 1, so densities are \
         particles per unit of area or volume). A new resource holds the realtime preset. Changes apply \
         live while the simulation runs.",
    ),
    (
        "ParticleSpawner",
        "Where and how particles start: one or more boxes (rectangles in 2D) filled on a grid, with an \
         initial velocity and a random jitter. The same random_seed always gives the same particles.",
    ),
    (
        "FluidSimulation2D",
        "A 2D SPH particle fluid (density and near density, pressure and near pressure, viscosity and gravity) \
         simulated in compute shaders and drawn as one MultiMesh, or in SURFACE mode as a body of water built \
         from it, with no GPU-to-CPU copy per frame. Drop it in a scene, press play. Lengths are in this \
         node's local units (pixels at scale 1), times in seconds.",
    ),
    (
        "FluidSimulation3D",
        "A 3D SPH particle fluid simulated in compute shaders, the same pipeline as FluidSimulation2D with \
         the dimension as a parameter, drawn as one MultiMesh of small spheres coloured by speed (or in \
         SURFACE mode as a screen-space water surface), written on the GPU with no per-frame readback. Drop \
         it in a scene, press play. Lengths are in this node's local units (metres), times in seconds, y up.",
    ),
];

/// The node properties holding resources whose `changed` makes the node's settings stale.
#[allow(dead_code)] // Read by the build script only.
pub const WATCHED: &[&str] = &["parameters", "spawner", "gradient"];

/// The fluid nodes' properties, in the inspector's order.
pub const NODE_PROPERTIES: &[Property] = &[
    shared(
        plain(
            "parameters",
            Kind::Other,
            "",
            "Physical parameters (a resource: save presets as .tres; realtime, water, seed and viscous ship in \
             addons/sph_fluid/presets/). Changes apply live. Empty until the node enters the tree, which then \
             gives it the realtime preset (the large-step position-based solver); water is the force-based, \
             many-substep reference.",
        ),
        ["Option<Gd<FluidParameters2D>>", "Option<Gd<FluidParameters3D>>"],
        ["None", "None"],
    ),
    shared(
        plain(
            "spawner",
            Kind::Other,
            "Spawn",
            "Where particles start. Changing it while running restarts the simulation. Empty until the node \
             enters the tree, which then gives it a default column of water.",
        ),
        ["Option<Gd<ParticleSpawner2D>>", "Option<Gd<ParticleSpawner3D>>"],
        ["None", "None"],
    ),
    Property {
        notes: [" Unit: px, in local coordinates.", " Unit: m, in local coordinates."],
        ..shared(
            plain(
                "bounds",
                Kind::Other,
                "Bounds",
                "The tank: particles bounce off its walls.",
            ),
            ["Rect2", "Aabb"],
            [
                "Rect2::new(Vector2::ZERO, Vector2::new(800.0, 500.0))",
                "Aabb::new(Vector3::ZERO, Vector3::new(1.6, 1.0, 0.6))",
            ],
        )
    },
    shared(
        plain(
            "show_bounds",
            Kind::Flag,
            "",
            "Draw the tank's edges (and, in the editor, the spawn regions and the particles to come).",
        ),
        ["bool", "bool"],
        ["true", "true"],
    ),
    shared(
        plain(
            "neighbour_search",
            Kind::Choice,
            "Simulation",
            "Neighbour search: Hash (O(N)) or BruteForce (O(N^2), the baseline).",
        ),
        ["NeighbourSearchMode", "NeighbourSearchMode"],
        ["NeighbourSearchMode::Hash", "NeighbourSearchMode::Hash"],
    ),
    shared(
        plain("paused", Kind::Flag, "", "Stops stepping; drawing and readback go on."),
        ["bool", "bool"],
        ["false", "false"],
    ),
    shared(
        plain(
            "force_cpu",
            Kind::Flag,
            "",
            "Run the f64 CPU reference solver instead of the GPU (also the automatic fallback where there is \
             no RenderingDevice). Takes effect on reset().",
        ),
        ["bool", "bool"],
        ["false", "false"],
    ),
    shared(
        Declaration {
            name: "max_particles",
            kind: Kind::Count,
            group: "",
            doc: "The particle budget: slots allocated for live particles, which add_particles() fills and \
                  remove_particles_in() frees. 0 allocates the spawner's count, or 16384 (at most what the device, or \
                  without a GPU the CPU, allows) when the node has emitters as it starts. A budget below the spawner's count is raised to \
                  it, with a warning. get_particle_count() is the live count. A change \
                  restarts the simulation.",
            d2: linear("particles", 0.0, 4194304.0, 1.0),
            d3: linear("particles", 0.0, 4194304.0, 1.0),
        },
        ["i32", "i32"],
        ["0", "0"],
    ),
    shared(
        plain(
            "remove_outside_bounds",
            Kind::Flag,
            "",
            "The tank's walls become an open edge: nothing holds the particles in, and a particle outside \
             the bounds at a step's start is removed (counted in get_particle_counts()). Colliders still \
             hold the water: give the tank a floor and the walls it keeps.",
        ),
        ["bool", "bool"],
        ["false", "false"],
    ),
    shared(
        plain(
            "profile_passes",
            Kind::Flag,
            "",
            "GPU timestamps around every pass of one step per frame, read by get_pass_times(), and in 3D \
             SURFACE mode around the surface's passes, read by get_surface_pass_times(): for profiling \
             (it adds a timestamp per pass; off by default).",
        ),
        ["bool", "bool"],
        ["false", "false"],
    ),
    shared(
        Declaration {
            name: "max_ticks_per_frame",
            kind: Kind::Count,
            group: "Frame budget",
            doc: "The frame budget, in ticks: at most this many physics ticks are simulated per rendered \
                  frame. When a frame is late, Godot runs several physics ticks before the next draw; past \
                  the budget the node skips them, so the fluid runs slower than real time instead of making \
                  every following frame slower still (one warning says so).",
            d2: linear("", 1.0, 8.0, 1.0),
            d3: linear("", 1.0, 8.0, 1.0),
        },
        ["i32", "i32"],
        ["4", "4"],
    ),
    shared(
        Declaration {
            name: "frame_budget_ms",
            kind: Kind::Number,
            group: "",
            doc: "The frame budget, in time (simulation per rendered frame): a tick past the first of a \
                  rendered frame runs only while the ticks so far, at the measured cost of one \
                  (get_step_ms() times its substeps), fit in it. The first tick always runs.",
            d2: linear("ms", 0.1, 1000.0, 0.1),
            d3: linear("ms", 0.1, 1000.0, 0.1),
        },
        ["f64", "f64"],
        ["25.0", "25.0"],
    ),
    Property {
        hints: ["flags_2d_physics", "flags_3d_physics"],
        notes: [
            " Bodies: StaticBody2D, AnimatableBody2D, CharacterBody2D and RigidBody2D, through their enabled \
             CollisionShape2D and CollisionPolygon2D children (at most 256 shapes with 8192 polygon vertices \
             in all).",
            " Bodies: StaticBody3D, AnimatableBody3D, CharacterBody3D and RigidBody3D, through their enabled \
             CollisionShape3D children (box, sphere, capsule, cylinder, convex polygon, world boundary; at \
             most 256 shapes with 8192 hull planes in all).",
        ],
        ..shared(
            plain(
                "collision_mask",
                Kind::Other,
                "Colliders",
                "Physics layers whose bodies the fluid flows around: every body in this node's world whose \
                 collision_layer shares a bit with this mask. 0 turns colliders off, and then they cost \
                 nothing.",
            ),
            ["u32", "u32"],
            ["1", "1"],
        )
    },
    shared(
        Declaration {
            name: "level_cell",
            kind: Kind::Number,
            group: "",
            doc: "The cell of the distance grids that level geometry is baked into (TileMapLayer tiles, \
                  concave polygons; in 3D trimeshes, height maps, CollisionPolygon3D, GridMap and CSG with \
                  collision), as a fraction of the preset's particle_spacing. Finer follows the geometry \
                  closer and costs memory and bake time by the square (2D) or cube (3D) of its inverse; \
                  geometry thinner than two cells is thickened to a wall about a spacing thick.",
            d2: linear("× particle_spacing", 0.1, 2.0, 0.01),
            d3: linear("× particle_spacing", 0.1, 2.0, 0.01),
        },
        ["f64", "f64"],
        ["0.5", "0.5"],
    ),
    shared(
        plain(
            "two_way_coupling",
            Kind::Flag,
            "",
            "The fluid pushes the rigid bodies it touches (buoyancy, drag), a few frames late; off, every body \
             is a fixed obstacle that moves the fluid but is not moved by it. Static, animatable, character \
             and frozen bodies are never pushed.",
        ),
        ["bool", "bool"],
        ["true", "true"],
    ),
    Property {
        notes: [
            " A body of mass M and area A floats when M < water_density A; 0.001 is water at 100 px per metre \
             in a layer 1 cm deep, with masses in kg.",
            " A body of mass M and volume V floats when M < water_density V; 1000 is water, with masses in kg.",
        ],
        ..shared(
            Declaration {
                name: "water_density",
                kind: Kind::Number,
                group: "",
                doc: "What the fluid at rest weighs for the bodies it pushes, in Godot mass units: a body \
                      sinks to the depth where it displaces its mass.",
                d2: exponential("per px²", 0.000000001, 1000.0, 0.000001),
                d3: exponential("per m³", 0.000001, 1000000.0, 0.001),
            },
            ["f64", "f64"],
            ["0.001", "1000.0"],
        )
    },
    shared(
        plain(
            "interaction_point",
            Kind::Other,
            "Interaction",
            "Point (local coordinates) the user pushes or pulls the fluid at.",
        ),
        ["Vector2", "Vector3"],
        ["Vector2::ZERO", "Vector3::ZERO"],
    ),
    shared(
        Declaration {
            name: "interaction_strength",
            kind: Kind::Number,
            group: "",
            doc: "Pull towards interaction_point at its centre (negative pushes, 0 is off).",
            d2: linear("px/s²", -1000000.0, 1000000.0, 1.0),
            d3: linear("m/s²", -10000.0, 10000.0, 0.01),
        },
        ["f64", "f64"],
        ["0.0", "0.0"],
    ),
    shared(
        Declaration {
            name: "interaction_radius",
            kind: Kind::Number,
            group: "",
            doc: "Reach of the interaction.",
            d2: linear("px", 0.0, 10000.0, 0.1),
            d3: linear("m", 0.0, 100.0, 0.001),
        },
        ["f64", "f64"],
        ["100.0", "0.3"],
    ),
    Property {
        notes: [
            " SURFACE: every particle adds a soft blob (two particle spacings wide) into a field over the \
             tank, and the field is thresholded with a smooth edge and a lighter rim, in the speed colours of \
             gradient (its alpha is not used).",
            " SURFACE draws for each viewport's current camera (split screen too), by screen-space fluid rendering: the particles \
             as spheres of particle_size into per-pixel depth and thickness, the depth smoothed by a \
             narrow-range filter that keeps silhouettes, normals from it, the scene behind refracted and \
             absorbed (Beer-Lambert) in the speed colours of gradient, and the surface lit by the scene's \
             lights, shadows and environment (its sky in the reflections). PARTICLES uses mesh, material_override and cast_shadows.",
        ],
        ..shared(
            plain(
                "render_mode",
                Kind::Choice,
                "Rendering",
                "How the fluid is drawn: PARTICLES (0) draws each particle; SURFACE (1) draws one body of \
                 water. Both run on the GPU with no readback, and switch live.",
            ),
            ["RenderMode", "RenderMode"],
            ["RenderMode::Particles", "RenderMode::Particles"],
        )
    },
    Property {
        notes: [
            " Texels per px (each side capped at 4096 texels): lower is faster and softer (the blobs are \
             added into fewer texels, and the edge is interpolated between them).",
            " A share of the viewport's resolution: lower is faster and blockier.",
        ],
        ..shared(
            Declaration {
                name: "surface_resolution_scale",
                kind: Kind::Number,
                group: "",
                doc: "SURFACE's resolution.",
                d2: linear("", 0.05, 2.0, 0.01),
                d3: linear("", 0.1, 1.0, 0.01),
            },
            ["f64", "f64"],
            ["0.5", "1.0"],
        )
    },
    shared(
        Declaration {
            name: "surface_absorption",
            kind: Kind::Number,
            group: "",
            doc: "SURFACE: how fast the water absorbs what its speed colour lacks, per metre of water the \
                  light crosses (Beer-Lambert: the scene behind keeps exp(-absorption x (1 - colour) x \
                  thickness) of each channel); the same rate makes thick water scatter its own colour. 0 is \
                  clear water.",
            d2: NONE,
            d3: linear("per m", 0.0, 1000.0, 0.1),
        },
        ["", "f64"],
        ["", "18.0"],
    ),
    shared(
        Declaration {
            name: "surface_refraction",
            kind: Kind::Number,
            group: "",
            doc: "SURFACE: how far the scene behind the water is bent, as a share of the screen per metre of \
                  water the view crosses, along the surface's normal. 0 shows the scene straight through.",
            d2: NONE,
            d3: linear("screen/m", 0.0, 10.0, 0.01),
        },
        ["", "f64"],
        ["", "0.6"],
    ),
    shared(
        Declaration {
            name: "surface_foam_threshold",
            kind: Kind::Number,
            group: "",
            doc: "SURFACE: the particle speed where white water starts: faster particles turn the water they are \
                  in white (opaque, rough, lit by the scene), fully at twice this speed, so a fast jet, a \
                  breaking wave or spray reads as foam. 0 (the default) is no foam.",
            d2: NONE,
            d3: linear("m/s", 0.0, 10000.0, 0.01),
        },
        ["", "f64"],
        ["", "0.0"],
    ),
    shared(
        Declaration {
            name: "surface_spray_density",
            kind: Kind::Number,
            group: "",
            doc: "SURFACE: the share of the rest density (target_density) under which a particle is spray: a \
                  particle that has left the water (few neighbours, so a low density) whitens what it is \
                  drawn in like foam, more the lower it is, fully under half this share. A lone particle keeps \
                  its own share (about 0.27 with the realtime preset), the still water's top layer about 1, so 0.6 \
                  whitens what flies apart and leaves the water clear. 0 is no spray, and costs nothing.",
            d2: NONE,
            d3: linear("× target_density", 0.0, 1.0, 0.01),
        },
        ["", "f64"],
        ["", "0.0"],
    ),
    Property {
        notes: [
            " PARTICLES mode.",
            " SURFACE draws spheres of at least 0.75 of the parameters' particle_spacing, so that a settled \
             fluid leaves no holes.",
        ],
        ..shared(
            Declaration {
                name: "particle_size",
                kind: Kind::Number,
                group: "",
                doc: "Drawn radius of a particle.",
                d2: linear("px", 0.0, 100.0, 0.01),
                d3: linear("m", 0.0, 1.0, 0.0001),
            },
            ["f64", "f64"],
            ["3.0", "0.012"],
        )
    },
    shared(
        Declaration {
            name: "speed_range",
            kind: Kind::Number,
            group: "",
            doc: "Speed at the end of gradient; slower particles take colours from its start.",
            d2: exponential("px/s", 0.001, 1000000.0, 0.1),
            d3: exponential("m/s", 0.001, 10000.0, 0.001),
        },
        ["f64", "f64"],
        ["600.0", "3.0"],
    ),
    shared(
        plain(
            "gradient",
            Kind::Other,
            "",
            "Colour by speed, from still (offset 0) to speed_range (offset 1); blue to red when empty (and \
             given on entering the tree).",
        ),
        ["Option<Gd<Gradient>>", "Option<Gd<Gradient>>"],
        ["None", "None"],
    ),
    Property {
        notes: [
            " Empty draws a disc (one quad per particle, the disc cut in its fragment shader). A mesh of your \
             own is drawn with the node's material, as is the disc when the node has a material.",
            " Empty draws sphere impostors (a camera-facing quad shaded as a lit sphere, coloured by speed). \
             A SphereMesh of radius 1 gives real spheres, at many times the triangles.",
        ],
        ..shared(
            plain(
                "mesh",
                Kind::Other,
                "",
                "Mesh of one particle, scaled by particle_size (a unit-radius mesh is drawn at that radius).",
            ),
            ["Option<Gd<Mesh>>", "Option<Gd<Mesh>>"],
            ["None", "None"],
        )
    },
    shared(
        plain(
            "material_override",
            Kind::Other,
            "",
            "Material for every particle instead of the mesh's own (the speed colour arrives as the vertex \
             colour: enable vertex_color_use_as_albedo to see it; a shader reads the speed, in m/s, as \
             INSTANCE_CUSTOM.x, and the last step's density over the rest density as INSTANCE_CUSTOM.y, \
             0 before a particle's first step).",
        ),
        ["", "Option<Gd<Material>>"],
        ["", "None"],
    ),
    shared(
        plain(
            "cast_shadows",
            Kind::Flag,
            "",
            "Particles cast shadows (where the renderer draws them).",
        ),
        ["", "bool"],
        ["", "true"],
    ),
];

/// The preset a FluidParameters resource was made from, beside its parameters.
#[allow(dead_code)] // Read by the build script only.
pub const PARAMETERS_PRESET: Property = shared(
    plain(
        "preset_name",
        Kind::Other,
        "",
        "The name of the preset these parameters were made from (FluidParameters{D}.preset() and the \
         shipped .tres set it; empty for a new resource, made from realtime). A value that is not finite \
         takes this preset's value, while the solver is the preset's; otherwise, or when empty, the value of \
         the preset the solver is tuned in (water for Forces, realtime for PositionBased).",
    ),
    ["GString", "GString"],
    ["GString::new()", "GString::new()"],
);

/// A spawner's regions, declared beside the settings of `sph_core`'s spawner table.
#[allow(dead_code)] // Read by the build script only.
pub const SPAWNER_REGIONS: Property = Property {
    notes: [" Rectangles, in px.", " Boxes, in m."],
    ..shared(
        plain(
            "regions",
            Kind::Other,
            "",
            "The regions to fill, in the simulation node's local coordinates. A running node sees a \
             new array assigned here; an array changed in place is seen after emit_changed() or the \
             node's reset().",
        ),
        ["Array<Rect2>", "Array<Aabb>"],
        [
            "array![Rect2::new(Vector2::new(20.0, 20.0), Vector2::new(260.0, 460.0))]",
            "array![Aabb::new(Vector3::new(0.02, 0.02, 0.02), Vector3::new(0.5, 0.6, 0.56))]",
        ],
    )
};
