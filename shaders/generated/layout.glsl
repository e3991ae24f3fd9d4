// Generated from gdextension/extension/src/gpu/layout.rs: do not edit.
// `UPDATE_GENERATED=1 cargo test` rewrites it; a test fails while it is stale.
#ifndef SPH_GENERATED_LAYOUT
#define SPH_GENERATED_LAYOUT

#define WORKGROUP_SIZE 64
#define GRADIENT_SAMPLES 64
#define EMPTY_CELL 0xFFFFFFFFu
#define INSTANCE_FLOATS_2D 12
#define SCAN_ITEMS_PER_THREAD 16
#define MAX_NEIGHBOURS 48u
#define SCAN_BLOCK 1024
#define MIN_DENSITY 1e-12
#define COINCIDENT_FRACTION 1e-6
#define MAX_CORRECTION_FRACTION 1e-1
#define HASH_PRIME_X 15823u
#define HASH_PRIME_Y 9737333u
#define HASH_PRIME_Z 440817757u

#define BINDING_PARAMS 0
#define BINDING_POSITIONS 1
#define BINDING_VELOCITIES 2
#define BINDING_PREDICTED 3
#define BINDING_VELOCITIES_NEXT 4
#define BINDING_CELL_KEYS 5
#define BINDING_CELL_COUNT 6
#define BINDING_CELL_START 7
#define BINDING_BLOCK_TOTALS 8
#define BINDING_ARRIVAL_IDS 9
#define BINDING_VIEW_PREDICTED 10
#define BINDING_VIEW_VELOCITIES 11
#define BINDING_VIEW_IDS 12
#define BINDING_VIEW_CELLS 13
#define BINDING_VIEW_DENSITIES 14
#define BINDING_VIEW_LAMBDAS 15
#define BINDING_VIEW_CORRECTED 16
#define BINDING_NEIGHBOUR_LISTS 17
#define BINDING_NEIGHBOUR_COUNTS 18
#define BINDING_INSTANCES 19
#define BINDING_GRADIENT 20
#define BINDING_STATS 21

struct SimParams2D {
    vec2 gravity;
    vec2 bounds_min;
    vec2 bounds_max;
    vec2 interaction_point;
    ivec2 grid_min;
    uvec2 grid_size;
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
    float min_pressure;
    uint particle_count;
    uint scan_blocks;
    uint table_mask;
    uint padding;
};

#endif
