// Generated from gdextension/extension/src/sim/gpu/layout.rs: do not edit.
// `UPDATE_GENERATED=1 cargo test` rewrites it; a test fails while it is stale.
#ifndef SPH_GENERATED_LAYOUT
#define SPH_GENERATED_LAYOUT

#define WORKGROUP_SIZE 64
#define GRADIENT_SAMPLES 64
#define SCAN_ITEMS_PER_THREAD 16
#define SCAN_BLOCK 1024
#define MAX_REMOVAL_SHAPES 64u
#define MIN_DENSITY 1e-12
#define COINCIDENT_FRACTION 1e-6
#define MAX_CORRECTION_FRACTION 5e-1
#define MAX_PROJECTION_FRACTION 1e-1
#define PAIR_OVERLAP_SHARE 2.5e-1
#define MAX_COLLIDERS 256u
#define MAX_COLLIDER_ENTRIES 8192u
#define COLLIDER_MARGIN_FRACTION 5e-2
#define NORMAL_STEP_FRACTION 1e-3
#define GRID_SHARE_STEP_FRACTION 2e-2
#define MAX_SWEEP_STEPS 16
#define NO_BODY 4294967295u
#define WALL_SAMPLES 33
#define BALL_CURVATURES 17
#define BODY_PUSH_CHANNELS 10u
#define PUSH_QUANTUM_FRACTION 9.5367431640625e-7
#define FIELD_CELL_WORDS 5u
#define FIELD_SHARE_QUANTUM 2.44140625e-4
#define SHAPE_BALL 0u
#define SHAPE_BOX 1u
#define SHAPE_CAPSULE 2u
#define SHAPE_CYLINDER 3u
#define SHAPE_HALF_SPACE 4u
#define SHAPE_POLYGON 5u
#define SHAPE_SEGMENTS 6u
#define SHAPE_CONVEX_HULL 7u
#define SHAPE_GRID 8u
#define HASH_PRIME_X 15823u
#define HASH_PRIME_Y 9737333u
#define HASH_PRIME_Z 440817757u

#if DIM == 2
#define INSTANCE_FLOATS 12u
#define INSTANCE_CUSTOM_FLOATS 0u
#define MAX_NEIGHBOURS 48u
#define MAX_VISITED 512u
#define SPIKY2_NORM 1.9098593
#define SPIKY3_NORM 3.1830988
#define POLY6_NORM 1.2732395
#endif
#if DIM == 3
#define INSTANCE_FLOATS 20u
#define INSTANCE_CUSTOM_FLOATS 4u
#define MAX_NEIGHBOURS 160u
#define MAX_VISITED 2048u
#define SPIKY2_NORM 2.387324
#define SPIKY3_NORM 4.774648
#define POLY6_NORM 1.5666815
#endif

#define BINDING_PARAMS 0
#define BINDING_POSITIONS 1
#define BINDING_VELOCITIES 2
#define BINDING_PREDICTED 3
#define BINDING_VELOCITIES_NEXT 4
#define BINDING_CELL_KEYS 5
#define BINDING_CELLS 6
#define BINDING_CELL_COUNT 7
#define BINDING_CELL_START 8
#define BINDING_BLOCK_TOTALS 9
#define BINDING_ARRIVAL_IDS 10
#define BINDING_VIEW_PREDICTED 11
#define BINDING_VIEW_VELOCITIES 12
#define BINDING_VIEW_IDS 13
#define BINDING_VIEW_CELLS 14
#define BINDING_VIEW_DENSITIES 15
#define BINDING_VIEW_LAMBDAS 16
#define BINDING_VIEW_CORRECTED 17
#define BINDING_NEIGHBOUR_LISTS 18
#define BINDING_NEIGHBOUR_COUNTS 19
#define BINDING_INSTANCES 20
#define BINDING_GRADIENT 21
#define BINDING_STATS 22
#define BINDING_COLLIDERS 23
#define BINDING_COLLIDER_TABLE 24
#define BINDING_BODY_PUSHES 25
#define BINDING_BALL_FRACTION 26
#define BINDING_CONVERGENCE 27
#define BINDING_FIELD 28
#define BINDING_IDS 29
#define BINDING_VIEW_POSITIONS 30
#define BINDING_POPULATION 31
#define BINDING_APPENDED 32
#define BINDING_REMOVALS 33
#define BINDING_DISTANCE_GRIDS 34
#define SURFACE_BINDING_PARAMS 0
#define SURFACE_BINDING_DEPTH_BITS 1
#define SURFACE_BINDING_THICKNESS 2
#define SURFACE_BINDING_COLOUR_SUMS 3
#define SURFACE_BINDING_DEPTH_A 4
#define SURFACE_BINDING_DEPTH_B 5
#define SURFACE_BINDING_INSTANCES 6
#define SURFACE_BINDING_IMAGE 7
#define SURFACE_BINDING_NORMALS 8

struct SimParams {
    vec4 gravity;
    vec4 bounds_min;
    vec4 bounds_max;
    vec4 interaction_point;
    ivec4 grid_min;
    uvec4 grid_size;
    float smoothing_radius;
    float target_density;
    float pressure_multiplier;
    float near_pressure_multiplier;
    float viscosity_strength;
    float acceleration_scale;
    float particle_mass;
    float collision_damping;
    float time_step;
    float interaction_radius;
    float interaction_strength;
    float particle_size;
    float speed_range;
    float max_speed;
    float relaxation;
    uint particle_count;
    uint scan_blocks;
    uint table_mask;
    uint collider_count;
    float collision_friction;
    float wall_fill;
    uint scanned_keys;
    float max_density_error;
    uint open_bounds;
    uint grid_count;
    float min_pair_distance;
    uint padding_2;
    uint padding_3;
};

struct FrameStatsBlock {
    uint rejected;
    uint max_speed_bits;
    uint max_acceleration_bits;
    uint list_overflows;
    uint max_iterations;
};
struct ConvergenceBlock {
    uint converged;
    uint iterations;
    uint padding_1;
    uint padding_2;
};

struct PopulationBlock {
    uint count;
    uint added;
    uint dropped;
    uint removed;
};

struct BatchBlock {
    uint count;
    uint first_id;
    uint ranges;
    uint first;
    float apart;
    uint padding_0;
    uint padding_1;
    uint padding_2;
};

struct ColliderBlock {
    vec4 centre;
    vec4 rotation;
    vec4 extents;
    vec4 linear_velocity;
    vec4 angular_velocity;
    vec4 centre_of_mass;
    uint kind;
    uint first_entry;
    uint entry_count;
    uint body;
    uvec4 grid_size;
};

struct FieldPush {
    vec4 origin;
    vec4 cell_size;
    uvec4 dims;
    float velocity_quantum;
    uint padding_0;
    uint padding_1;
    uint padding_2;
};

struct SurfaceParams {
    mat4 local_to_view;
    mat4 projection;
    mat4 inverse_projection;
    vec2 size;
    float radius;
    uint count;
    float filter_sigma;
    float filter_range;
    float foam_speed;
    float spray_density;
};
struct SmoothRound {
    uint source;
    uint axis;
    uint padding_1;
    uint padding_2;
};

#endif
