// Shared by every 2D fluid pass: the parameter block, the particle buffers, the SPH kernels of the
// seed paper (eqs. 1, 2, 5, 7) normalised for 2D, and the spatial hash. The CPU reference
// (gdextension/core) implements the same maths in f64.
#ifndef SPH_COMMON
#define SPH_COMMON

#include "generated/layout.glsl"

// Variants the library compiles (see Features in gpu_fluid_2d.rs); a feature that is off is
// compiled out. The defaults are what glslangValidator sees without -D.
#ifndef NEIGHBOUR_SEARCH_HASH
#define NEIGHBOUR_SEARCH_HASH 1
#endif
#ifndef NEAR_PRESSURE
#define NEAR_PRESSURE 1
#endif
#ifndef VISCOSITY
#define VISCOSITY 1
#endif
// Hash mode over a dense grid (SimParams2D.grid_size is not 0): neighbour walks take rows.
#ifndef DENSE_GRID
#define DENSE_GRID 1
#endif
// A pass that walks the neighbour lists, which the step's first neighbour pass wrote, instead
// of the cells (a pass sets it before including this file, or the library per variant).
#ifndef NEIGHBOURS_FROM_LIST
#define NEIGHBOURS_FROM_LIST 0
#endif

layout(local_size_x = WORKGROUP_SIZE) in;

layout(set = 0, binding = BINDING_PARAMS, std430) readonly buffer ParamsBuffer { SimParams2D params; };
layout(set = 0, binding = BINDING_POSITIONS, std430) buffer PositionsBuffer { vec2 positions[]; };
layout(set = 0, binding = BINDING_VELOCITIES, std430) buffer VelocitiesBuffer { vec2 velocities[]; };
layout(set = 0, binding = BINDING_PREDICTED, std430) buffer PredictedBuffer { vec2 predicted[]; };
layout(set = 0, binding = BINDING_VELOCITIES_NEXT, std430) buffer VelocitiesNextBuffer { vec2 velocities_next[]; };
layout(set = 0, binding = BINDING_CELL_KEYS, std430) buffer CellKeysBuffer { uvec4 cell_keys[]; };
layout(set = 0, binding = BINDING_CELL_COUNT, std430) buffer CellCountBuffer { uint cell_count[]; };
layout(set = 0, binding = BINDING_CELL_START, std430) buffer CellStartBuffer { uint cell_start[]; };
layout(set = 0, binding = BINDING_BLOCK_TOTALS, std430) buffer BlockTotalsBuffer { uint block_totals[]; };
layout(set = 0, binding = BINDING_ARRIVAL_IDS, std430) buffer ArrivalIdsBuffer { uint arrival_ids[]; };
layout(set = 0, binding = BINDING_VIEW_PREDICTED, std430) buffer ViewPredictedBuffer { vec2 view_predicted[]; };
layout(set = 0, binding = BINDING_VIEW_VELOCITIES, std430) buffer ViewVelocitiesBuffer { vec2 view_velocities[]; };
layout(set = 0, binding = BINDING_VIEW_IDS, std430) buffer ViewIdsBuffer { uint view_ids[]; };
layout(set = 0, binding = BINDING_VIEW_CELLS, std430) buffer ViewCellsBuffer { ivec2 view_cells[]; };
layout(set = 0, binding = BINDING_VIEW_DENSITIES, std430) buffer ViewDensitiesBuffer { vec2 view_densities[]; };
layout(set = 0, binding = BINDING_VIEW_LAMBDAS, std430) buffer ViewLambdasBuffer { float view_lambdas[]; };
layout(set = 0, binding = BINDING_NEIGHBOUR_LISTS, std430) buffer NeighbourListsBuffer { uint neighbour_lists[]; };
layout(set = 0, binding = BINDING_NEIGHBOUR_COUNTS, std430) buffer NeighbourCountsBuffer { uint neighbour_counts[]; };
layout(set = 0, binding = BINDING_VIEW_CORRECTED, std430) buffer ViewCorrectedBuffer { vec2 view_corrected[]; };
// Read back a few frames late for the adaptive substeps (and on request); positive floats keep
// their order as uint bits, so atomicMax works on them.
layout(set = 0, binding = BINDING_STATS, std430) buffer StatsBuffer {
    uint rejected;
    uint max_speed_bits;
    uint max_acceleration_bits;
    uint list_overflows;
} stats;

const float PI = 3.14159265358979323846;

// Density kernel (seed eq. 1): 6 (h-d)^2 / (pi h^4).
float spiky2(float d, float h) {
    float v = max(h - d, 0.0);
    return 6.0 * v * v / (PI * h * h * h * h);
}

// Near-density kernel (seed eq. 2, with the cube that eq. 5 differentiates): 10 (h-d)^3 / (pi h^5).
float spiky3(float d, float h) {
    float v = max(h - d, 0.0);
    return 10.0 * v * v * v / (PI * h * h * h * h * h);
}

// d/dd of spiky2: the pressure term of seed eq. 5 before halving the shared pressure.
float spiky2_derivative(float d, float h) {
    float v = max(h - d, 0.0);
    return -12.0 * v / (PI * h * h * h * h);
}

// d/dd of spiky3: the near-pressure term of seed eq. 5.
float spiky3_derivative(float d, float h) {
    float v = max(h - d, 0.0);
    return -30.0 * v * v / (PI * h * h * h * h * h);
}

// Viscosity weight (seed eq. 7): 4 (h^2-d^2)^3 / (pi h^8).
float poly6(float d, float h) {
    float v = max(h * h - d * d, 0.0);
    float h4 = h * h * h * h;
    return 4.0 * v * v * v / (PI * h4 * h4);
}

// The user's push or pull at x (before the acceleration scale): towards the interaction point,
// falling linearly to 0 at its radius.
vec2 interaction_acceleration(vec2 x) {
    vec2 offset = params.interaction_point - x;
    float d = length(offset);
    if (params.interaction_strength == 0.0 || d <= 0.0 || d >= params.interaction_radius) {
        return vec2(0.0);
    }
    return offset / d * (params.interaction_strength * (1.0 - d / params.interaction_radius));
}

// The last cell of the dense grid (its size is 0 where the cells are hashed instead).
ivec2 grid_max() {
    return params.grid_min + ivec2(params.grid_size) - 1;
}

// The cell a particle at p is filed in: floor(p / h), kept inside the dense grid (a predicted
// position can leave the tank; clamping moves a cell by at most as much as the position, so
// neighbours stay in neighbouring cells).
ivec2 cell_of(vec2 p) {
    ivec2 cell = ivec2(floor(p / params.smoothing_radius));
    return params.grid_size.x != 0u ? clamp(cell, params.grid_min, grid_max()) : cell;
}

// A cell's key: its row-major index in the dense grid (rows contiguous, no collisions), or the
// hash with wrapping u32 arithmetic, as the CPU's `Space2::cell_hash`.
uint cell_key(ivec2 cell) {
    if (params.grid_size.x != 0u) {
        ivec2 at = cell - params.grid_min;
        return uint(at.y) * params.grid_size.x + uint(at.x);
    }
    return (uint(cell.x) * HASH_PRIME_X + uint(cell.y) * HASH_PRIME_Y) & params.table_mask;
}

// PCG hash (Jarzynski and Olano 2020), as the CPU's `pcg_hash`.
uint pcg_hash(uint x) {
    uint state = x * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Direction between two particles at the same point: deterministic, and exactly opposite for the
// swapped pair, so the pair's forces still cancel (no NaN from 0/0).
vec2 coincident_direction(uint i, uint j) {
    uint lo = min(i, j);
    uint hi = max(i, j);
    float angle = float(pcg_hash(lo ^ pcg_hash(hi))) * (6.28318530717958647692 / 4294967296.0);
    return vec2(cos(angle), sin(angle)) * (i < j ? 1.0 : -1.0);
}

// The unit direction from particle i to its neighbour j at `offset` (of length d, squared d2),
// or the coincident direction for a pair closer than sqrt(coincident2), as the CPU's
// `pair_direction`.
vec2 pair_direction(uint i, uint j, vec2 offset, float d, float d2, float coincident2) {
    return d2 < coincident2 ? coincident_direction(i, j) : offset / d;
}

// Visits every slot j of the neighbour-search order whose particle may lie within h of slot s,
// in the order the CPU reference uses. Hash mode walks the 3x3 cells around the cell slot s was
// hashed in, skipping the entries of other cells that share a key (the integer cells stored at
// hashing time, so rounding cannot drop a neighbour); brute force visits every particle. A pass
// with NEIGHBOURS_FROM_LIST walks slot s's list instead: a flat loop over the ~20 slots that
// were within h, where the cells give ~60 candidates in nine runs of varying length.
#if NEIGHBOURS_FROM_LIST
#define FOR_EACH_NEIGHBOUR(s, j)                                                                \
    uint listed_ = neighbour_counts[s];                                                         \
    for (uint k_ = 0u; k_ < listed_; ++k_) {                                                    \
        uint j = neighbour_lists[k_ * params.particle_count + s];
#define END_FOR_EACH_NEIGHBOUR }
#elif NEIGHBOUR_SEARCH_HASH && DENSE_GRID
// The dense grid's rows are contiguous: each of the three rows is one run of slots, cells x-1,
// x and x+1 in that order (the CPU's order), with no other cells' particles to skip.
#define FOR_EACH_NEIGHBOUR(s, j)                                                                \
    ivec2 centre_cell_ = view_cells[s];                                                         \
    ivec2 last_cell_ = grid_max();                                                              \
    for (int oy_ = -1; oy_ <= 1; ++oy_) {                                                       \
        int y_ = centre_cell_.y + oy_;                                                          \
        if (y_ < params.grid_min.y || y_ > last_cell_.y) continue;                              \
        uint first_ = cell_key(ivec2(max(centre_cell_.x - 1, params.grid_min.x), y_));          \
        uint last_ = cell_key(ivec2(min(centre_cell_.x + 1, last_cell_.x), y_));                \
        uint end_ = cell_start[last_] + cell_count[last_];                                      \
        for (uint j = cell_start[first_]; j < end_; ++j) {
#define END_FOR_EACH_NEIGHBOUR }}
#elif NEIGHBOUR_SEARCH_HASH
#define FOR_EACH_NEIGHBOUR(s, j)                                                                \
    ivec2 centre_cell_ = view_cells[s];                                                         \
    for (int oy_ = -1; oy_ <= 1; ++oy_)                                                         \
        for (int ox_ = -1; ox_ <= 1; ++ox_) {                                                   \
            ivec2 cell_ = centre_cell_ + ivec2(ox_, oy_);                                       \
            uint key_ = cell_key(cell_);                                                        \
            uint end_ = cell_start[key_] + cell_count[key_];                                    \
            for (uint j = cell_start[key_]; j < end_; ++j) {                                    \
                if (view_cells[j] != cell_) continue;
#define END_FOR_EACH_NEIGHBOUR }}
#else
#define FOR_EACH_NEIGHBOUR(s, j) for (uint j = 0u; j < params.particle_count; ++j) {
#define END_FOR_EACH_NEIGHBOUR }
#endif

// The speed limit both integrate passes apply: v, at most max_speed long.
vec2 clamp_speed(vec2 v) {
    float speed = length(v);
    return speed > params.max_speed ? v * (params.max_speed / speed) : v;
}

// The end of a step for particle `id` (both integrate passes): the new state, or, where it is
// not finite, the old position kept and the particle stopped, and counted.
void store_state(uint id, vec2 x, vec2 v) {
    if (any(isnan(x)) || any(isinf(x)) || any(isnan(v)) || any(isinf(v))) {
        velocities[id] = vec2(0.0);
        atomicAdd(stats.rejected, 1u);
        return;
    }
    positions[id] = x;
    velocities[id] = v;
    atomicMax(stats.max_speed_bits, floatBitsToUint(length(v)));
}

// The pass that walks the cells writes each slot's list: every slot within h (s itself
// included), in visiting order, the first MAX_NEIGHBOURS of them; a slot with more is counted.
void list_neighbour(uint s, uint j, inout uint listed) {
    if (listed < MAX_NEIGHBOURS) {
        neighbour_lists[listed * params.particle_count + s] = j;
    }
    listed += 1u;
}

void close_neighbour_list(uint s, uint listed) {
    neighbour_counts[s] = min(listed, MAX_NEIGHBOURS);
    if (listed > MAX_NEIGHBOURS) {
        atomicAdd(stats.list_overflows, 1u);
    }
}

#endif
