// Shared by every fluid pass, in 2D and 3D: the dimension's vector types, the parameter block,
// the particle buffers, the SPH kernels of the seed paper (eqs. 1, 2, 5, 7) with the dimension's
// normalisation, and the spatial hash. The CPU reference (gdextension/core) implements the same
// maths in f64.
#ifndef SPH_COMMON
#define SPH_COMMON

// The dimension each pass is compiled for (the library sets it per variant; 2 is what
// glslangValidator sees without -D).
#ifndef DIM
#define DIM 2
#endif

#include "generated/layout.glsl"

// Vectors of the dimension: VEC in the maths, STORED_VEC in buffers (vec4 in 3D, never vec3,
// whose std430 alignment is the report's own 3D bug), AXES the components of a vec4 field of
// the parameter block that the dimension uses.
#if DIM == 3
#define VEC vec3
#define IVEC ivec3
#define STORED_VEC vec4
#define STORED_IVEC ivec4
#define AXES xyz
#define STORE(v) vec4((v), 0.0)
#define STORE_CELL(c) ivec4((c), 0)
#else
#define VEC vec2
#define IVEC ivec2
#define STORED_VEC vec2
#define STORED_IVEC ivec2
#define AXES xy
#define STORE(v) (v)
#define STORE_CELL(c) (c)
#endif
// A stored vector (or cell) as the maths type.
#define LOAD(v) ((v).AXES)

// Variants the library compiles (see Features in sim/gpu/passes.rs); a feature that is off is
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
// Colliders in the scene (SimParams.collider_count > 0): the passes that move particles include
// colliders.glsl.
#ifndef COLLIDERS
#define COLLIDERS 1
#endif
// More colliders than every thread visits on its own (UNCULLED_COLLIDERS): each workgroup first
// finds those near its particles.
#ifndef COLLIDER_CULLING
#define COLLIDER_CULLING 1
#endif
// Position-based solver with a max_density_error: the constraint pass sums the compression per
// workgroup, 76_pbf_converged decides the stop, and the later passes of a converged step skip
// their work.
#ifndef ERROR_CONTROL
#define ERROR_CONTROL 1
#endif
// Hash mode over a dense grid (SimParams.grid_size is not 0): neighbour walks take rows.
#ifndef DENSE_GRID
#define DENSE_GRID 1
#endif
// A pass that walks the neighbour lists, which the step's first neighbour pass wrote, instead
// of the cells (a pass sets it before including this file, or the library per variant).
#ifndef NEIGHBOURS_FROM_LIST
#define NEIGHBOURS_FROM_LIST 0
#endif

layout(local_size_x = WORKGROUP_SIZE) in;

layout(set = 0, binding = BINDING_PARAMS, std430) readonly buffer ParamsBuffer { SimParams params; };
layout(set = 0, binding = BINDING_POSITIONS, std430) buffer PositionsBuffer { STORED_VEC positions[]; };
layout(set = 0, binding = BINDING_VELOCITIES, std430) buffer VelocitiesBuffer { STORED_VEC velocities[]; };
layout(set = 0, binding = BINDING_PREDICTED, std430) buffer PredictedBuffer { STORED_VEC predicted[]; };
layout(set = 0, binding = BINDING_VELOCITIES_NEXT, std430) buffer VelocitiesNextBuffer { STORED_VEC velocities_next[]; };
layout(set = 0, binding = BINDING_CELL_KEYS, std430) buffer CellKeysBuffer { uvec2 cell_keys[]; };
layout(set = 0, binding = BINDING_CELLS, std430) buffer CellsBuffer { STORED_IVEC cells[]; };
layout(set = 0, binding = BINDING_CELL_COUNT, std430) buffer CellCountBuffer { uint cell_count[]; };
layout(set = 0, binding = BINDING_CELL_START, std430) buffer CellStartBuffer { uint cell_start[]; };
layout(set = 0, binding = BINDING_BLOCK_TOTALS, std430) buffer BlockTotalsBuffer { uint block_totals[]; };
layout(set = 0, binding = BINDING_ARRIVAL_IDS, std430) buffer ArrivalIdsBuffer { uint arrival_ids[]; };
layout(set = 0, binding = BINDING_VIEW_PREDICTED, std430) buffer ViewPredictedBuffer { STORED_VEC view_predicted[]; };
layout(set = 0, binding = BINDING_VIEW_VELOCITIES, std430) buffer ViewVelocitiesBuffer { STORED_VEC view_velocities[]; };
layout(set = 0, binding = BINDING_VIEW_IDS, std430) buffer ViewIdsBuffer { uint view_ids[]; };
layout(set = 0, binding = BINDING_VIEW_CELLS, std430) buffer ViewCellsBuffer { STORED_IVEC view_cells[]; };
layout(set = 0, binding = BINDING_VIEW_DENSITIES, std430) buffer ViewDensitiesBuffer { vec2 view_densities[]; };
layout(set = 0, binding = BINDING_VIEW_LAMBDAS, std430) buffer ViewLambdasBuffer { float view_lambdas[]; };
layout(set = 0, binding = BINDING_NEIGHBOUR_LISTS, std430) buffer NeighbourListsBuffer { uint neighbour_lists[]; };
layout(set = 0, binding = BINDING_NEIGHBOUR_COUNTS, std430) buffer NeighbourCountsBuffer { uint neighbour_counts[]; };
layout(set = 0, binding = BINDING_VIEW_CORRECTED, std430) buffer ViewCorrectedBuffer { STORED_VEC view_corrected[]; };
// The CPU's ball_fraction_table, whose first row is the plane's wall fraction (a buffer, not a
// constant array: see Binding::BallFraction).
layout(set = 0, binding = BINDING_BALL_FRACTION, std430) readonly buffer BallFractionBuffer { float ball_fraction_table[]; };
layout(set = 0, binding = BINDING_IDS, std430) buffer IdsBuffer { uint ids[]; };
layout(set = 0, binding = BINDING_VIEW_POSITIONS, std430) buffer ViewPositionsBuffer { STORED_VEC view_positions[]; };
// Which slots hold particles (the CPU's sph_core::population); read back with the statistics.
layout(set = 0, binding = BINDING_POPULATION, std430) buffer PopulationBuffer { PopulationBlock population; };
// Read back a few frames late for the adaptive substeps and the rejected count; positive floats
// keep their order as uint bits, so atomicMax works on them.
layout(set = 0, binding = BINDING_STATS, std430) buffer StatsBuffer { FrameStatsBlock stats; };
// The position-based step's stop under a max_density_error (ConvergenceBlock), then the
// constraint pass's compression sum per workgroup.
layout(set = 0, binding = BINDING_CONVERGENCE, std430) buffer ConvergenceBuffer {
    ConvergenceBlock convergence;
    float error_partials[];
};

const float PI = 3.14159265358979323846;

// h^DIM: the kernels' normalisations are SPIKY2_NORM / h^(DIM+2) and so on (the constants
// come from the CPU's `Space` impls, through the generated layout).
float h_pow_dim(float h) {
#if DIM == 3
    return h * h * h;
#else
    return h * h;
#endif
}

// Density kernel (seed eq. 1): C (h-d)^2 / h^(DIM+2).
float spiky2(float d, float h) {
    float v = max(h - d, 0.0);
    return SPIKY2_NORM * v * v / (h_pow_dim(h) * h * h);
}

// Near-density kernel (seed eq. 2, with the cube that eq. 5 differentiates): C (h-d)^3 / h^(DIM+3).
float spiky3(float d, float h) {
    float v = max(h - d, 0.0);
    return SPIKY3_NORM * v * v * v / (h_pow_dim(h) * h * h * h);
}

// d/dd of spiky2: the pressure term of seed eq. 5 before halving the shared pressure.
float spiky2_derivative(float d, float h) {
    float v = max(h - d, 0.0);
    return -2.0 * SPIKY2_NORM * v / (h_pow_dim(h) * h * h);
}

// d/dd of spiky3: the near-pressure term of seed eq. 5.
float spiky3_derivative(float d, float h) {
    float v = max(h - d, 0.0);
    return -3.0 * SPIKY3_NORM * v * v / (h_pow_dim(h) * h * h * h);
}

// Viscosity weight (seed eq. 7): C (h^2-d^2)^3 / h^(6+DIM).
float poly6(float d, float h) {
    float v = max(h * h - d * d, 0.0);
    float h3 = h * h * h;
    return POLY6_NORM * v * v * v / (h3 * h3 * h_pow_dim(h));
}

// The user's push or pull at x (before the acceleration scale): towards the interaction point,
// falling linearly to 0 at its radius.
VEC interaction_acceleration(VEC x) {
    VEC offset = params.interaction_point.AXES - x;
    float d = length(offset);
    if (params.interaction_strength == 0.0 || d <= 0.0 || d >= params.interaction_radius) {
        return VEC(0.0);
    }
    return offset / d * (params.interaction_strength * (1.0 - d / params.interaction_radius));
}

// The first and last cell of the dense grid (its size is 0 where the cells are hashed instead).
IVEC grid_min() {
    return params.grid_min.AXES;
}

IVEC grid_max() {
    return params.grid_min.AXES + IVEC(params.grid_size.AXES) - 1;
}

// The cell a particle at p is filed in: floor(p / h), kept inside the dense grid (a predicted
// position can leave the tank; clamping moves a cell by at most as much as the position, so
// neighbours stay in neighbouring cells).
IVEC cell_of(VEC p) {
    IVEC cell = IVEC(floor(p / params.smoothing_radius));
    return params.grid_size.x != 0u ? clamp(cell, grid_min(), grid_max()) : cell;
}

// A cell's key: its index in the dense grid (x fastest, then y, then z: rows along x are
// contiguous, no collisions), or the hash with wrapping u32 arithmetic, as the CPU's
// `Space::cell_hash`.
uint cell_key(IVEC cell) {
    if (params.grid_size.x != 0u) {
        IVEC at = cell - grid_min();
        uint index = uint(at.y) * params.grid_size.x + uint(at.x);
#if DIM == 3
        index += uint(at.z) * params.grid_size.x * params.grid_size.y;
#endif
        return index;
    }
    uint key = uint(cell.x) * HASH_PRIME_X + uint(cell.y) * HASH_PRIME_Y;
#if DIM == 3
    key += uint(cell.z) * HASH_PRIME_Z;
#endif
    return key & params.table_mask;
}

// The first slot of a key's run in the sorted order: its start within its block of the scan
// plus the block's offset (added here, where it is read, instead of by a pass of its own over
// the whole table: one dispatch less per step).
uint run_start(uint key) {
    return cell_start[key] + block_totals[key / SCAN_BLOCK];
}

// The key a removed particle gets: the last one counted, past every cell's, so that the
// counting sort puts the removed after the live particles.
#define REMOVED_KEY (params.scanned_keys - 1u)

// Slots holding particles at the step's start (the live ones, then those appended since; the
// count passes the budget when an append found no room).
uint stored_count() {
    return min(population.count, params.particle_count);
}

// Live particles, once the step's sort has run: the removed ones' run starts where they end.
uint live_count() {
    return run_start(REMOVED_KEY);
}

// PCG hash (Jarzynski and Olano 2020), as the CPU's `pcg_hash`.
uint pcg_hash(uint x) {
    uint state = x * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// Direction between two particles at the same point: deterministic, and exactly opposite for the
// swapped pair, so the pair's forces still cancel (no NaN from 0/0). As the CPU's
// `Space::coincident_direction`: an angle in 2D, uniform on the sphere in 3D.
VEC coincident_direction(uint i, uint j) {
    uint lo = min(i, j);
    uint hi = max(i, j);
    uint first = pcg_hash(lo ^ pcg_hash(hi));
    float angle = float(first) * (6.28318530717958647692 / 4294967296.0);
    float sign = i < j ? 1.0 : -1.0;
#if DIM == 3
    float cos_theta = float(pcg_hash(first)) * (2.0 / 4294967296.0) - 1.0;
    float sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    return vec3(sin_theta * cos(angle), sin_theta * sin(angle), cos_theta) * sign;
#else
    return vec2(cos(angle), sin(angle)) * sign;
#endif
}

// The unit direction from particle i to its neighbour j at `offset` (of length d, squared d2),
// or the coincident direction for a pair closer than sqrt(coincident2), as the CPU's
// `pair_direction`.
VEC pair_direction(uint i, uint j, VEC offset, float d, float d2, float coincident2) {
    return d2 < coincident2 ? coincident_direction(i, j) : offset / d;
}

// Visits every slot j of the neighbour-search order whose particle may lie within h of slot s,
// in the order the CPU reference uses (x innermost, then y, then z). Hash mode walks the 3x3
// (3x3x3) cells around the cell slot s was hashed in, skipping the entries of other cells that
// share a key (the integer cells stored at hashing time, so rounding cannot drop a neighbour);
// brute force visits every particle. A pass with NEIGHBOURS_FROM_LIST walks slot s's list
// instead: a flat loop over the slots that were within h, where the cells give about three
// times as many candidates in runs of varying length. A walk over the cells visits at most
// MAX_VISITED slots (the CPU's `Space::MAX_VISITED`): many particles in few cells would make one
// pass quadratic in N; NEIGHBOUR_WALK_CAPPED says after the loop whether it stopped there.
#if DIM == 3
// The loop over the layers of cells (z) around the centre; one layer in 2D.
#define FOR_EACH_LAYER_ for (int oz_ = -1; oz_ <= 1; ++oz_)
#define LAYER_CELL_(x, y) ivec3((x), (y), centre_cell_.z + oz_)
#define LAYER_INSIDE_ (centre_cell_.z + oz_ >= grid_min().z && centre_cell_.z + oz_ <= last_cell_.z)
#else
#define FOR_EACH_LAYER_
#define LAYER_CELL_(x, y) ivec2((x), (y))
#define LAYER_INSIDE_ true
#endif
#if NEIGHBOURS_FROM_LIST
#define FOR_EACH_NEIGHBOUR(s, j)                                                                \
    uint listed_ = neighbour_counts[s];                                                         \
    for (uint k_ = 0u; k_ < listed_; ++k_) {                                                    \
        uint j = neighbour_lists[k_ * params.particle_count + s];
#define END_FOR_EACH_NEIGHBOUR }
#define NEIGHBOUR_WALK_CAPPED false
#elif NEIGHBOUR_SEARCH_HASH && DENSE_GRID
// The dense grid's rows along x are contiguous: each of the 3 (9) rows is one run of slots,
// cells x-1, x and x+1 in that order (the CPU's order), with no other cells' particles to skip.
#define FOR_EACH_NEIGHBOUR(s, j)                                                                \
    IVEC centre_cell_ = LOAD(view_cells[s]);                                                    \
    IVEC last_cell_ = grid_max();                                                               \
    uint visited_ = 0u;                                                                         \
    FOR_EACH_LAYER_                                                                             \
    for (int oy_ = -1; oy_ <= 1; ++oy_) {                                                       \
        int y_ = centre_cell_.y + oy_;                                                          \
        if (y_ < grid_min().y || y_ > last_cell_.y || !LAYER_INSIDE_) continue;                 \
        uint first_ = cell_key(LAYER_CELL_(max(centre_cell_.x - 1, grid_min().x), y_));         \
        uint last_ = cell_key(LAYER_CELL_(min(centre_cell_.x + 1, last_cell_.x), y_));          \
        uint end_ = run_start(last_) + cell_count[last_];                                       \
        for (uint j = run_start(first_); j < end_ && visited_ < MAX_VISITED; ++j, ++visited_) {
#define END_FOR_EACH_NEIGHBOUR }}
#define NEIGHBOUR_WALK_CAPPED (visited_ >= MAX_VISITED)
#elif NEIGHBOUR_SEARCH_HASH
#define FOR_EACH_NEIGHBOUR(s, j)                                                                \
    IVEC centre_cell_ = LOAD(view_cells[s]);                                                    \
    uint visited_ = 0u;                                                                         \
    FOR_EACH_LAYER_                                                                             \
    for (int oy_ = -1; oy_ <= 1; ++oy_)                                                         \
        for (int ox_ = -1; ox_ <= 1; ++ox_) {                                                   \
            IVEC cell_ = LAYER_CELL_(centre_cell_.x + ox_, centre_cell_.y + oy_);               \
            uint key_ = cell_key(cell_);                                                        \
            uint start_ = run_start(key_);                                                      \
            uint end_ = start_ + cell_count[key_];                                              \
            for (uint j = start_; j < end_ && visited_ < MAX_VISITED; ++j, ++visited_) {        \
                if (LOAD(view_cells[j]) != cell_) continue;
#define END_FOR_EACH_NEIGHBOUR }}
#define NEIGHBOUR_WALK_CAPPED (visited_ >= MAX_VISITED)
#else
// Brute force is run only up to MAX_BRUTE_FORCE_PARTICLES (the driver searches with the hash
// above it).
#define FOR_EACH_NEIGHBOUR(s, j) for (uint j = 0u; j < live_count(); ++j) {
#define END_FOR_EACH_NEIGHBOUR }
#define NEIGHBOUR_WALK_CAPPED false
#endif

// The end of a step clears the hash's per-key counts for the next step's predict pass, which
// counts into them: each of the N threads (one per slot of the budget, live or not) clears every
// N-th key the step counted into (the dense grid's, or the table's 2N or more). Keys beyond the
// grid's stay 0 since the last hashed step. No pass after an integrate pass reads the counts
// (its neighbours come from the lists).
// Thread 0 also counts the particles that the sort put past the live ones as removed, and
// makes the live count the next step's. Every thread of the budget calls it, before it returns
// (no other thread of an integrate pass reads the counts it writes).
void finish_step(uint i) {
    for (uint k = i; k < params.scanned_keys; k += params.particle_count) {
        cell_count[k] = 0u;
    }
    if (i == 0u) {
        uint live = live_count();
        population.removed += stored_count() - live;
        population.count = live;
    }
}

// p inside the tank (open bounds hold nothing in).
VEC clamp_to_bounds(VEC p) {
    return params.open_bounds != 0u ? p : clamp(p, params.bounds_min.AXES, params.bounds_max.AXES);
}

// Whether p is outside the tank.
bool outside_bounds(VEC p) {
    return any(lessThan(p, params.bounds_min.AXES)) || any(greaterThan(p, params.bounds_max.AXES));
}

// The fraction of the density kernel's weight beyond a wall at distance d (what the wall adds
// to a particle's density, relative to rest, had it particles) and its derivative in d: the
// CPU's table (the ball table's first row), linearly interpolated.
vec2 wall_fraction(float d) {
    float h = params.smoothing_radius;
    float at = clamp(d / h, 0.0, 1.0) * float(WALL_SAMPLES - 1);
    int k = min(int(at), WALL_SAMPLES - 2);
    float slope = ball_fraction_table[k + 1] - ball_fraction_table[k];
    return vec2(ball_fraction_table[k] + slope * (at - float(k)), slope * float(WALL_SAMPLES - 1) / h);
}

// The tank's walls within h of p, as the colliders' density term sees them (fluid at rest
// beyond them, counted wall_fill times, so the fluid near them is not squeezed to make up for
// the neighbours it lacks): the share of a full neighbourhood outside the tank, and in
// `gradient` its gradient, as the CPU's `tank_walls`. The share inside is the product over the
// axes of the share between each axis' two walls, as a box collider's; a sum of the walls'
// shares would count a corner's twice.
float tank_walls(VEC p, out VEC gradient) {
    float h = params.smoothing_radius;
    gradient = VEC(0.0);
    if (params.wall_fill <= 0.0 || params.open_bounds != 0u) {
        return 0.0;
    }
    // Per axis: the share between its two walls, and that share's derivative along the axis.
    VEC inside = VEC(1.0);
    VEC slopes = VEC(0.0);
    for (int axis = 0; axis < DIM; ++axis) {
        float low = max(p[axis] - params.bounds_min[axis], 0.0);
        float high = max(params.bounds_max[axis] - p[axis], 0.0);
        if (low < h) {
            vec2 wall = wall_fraction(low);
            inside[axis] -= wall.x;
            slopes[axis] -= wall.y;
        }
        if (high < h) {
            vec2 wall = wall_fraction(high);
            inside[axis] -= wall.x;
            slopes[axis] += wall.y;
        }
    }
    float kept = 1.0;
    for (int axis = 0; axis < DIM; ++axis) {
        kept *= inside[axis];
        // The outside share's derivative: minus the inside product's.
        float g = -slopes[axis];
        for (int other = 0; other < DIM; ++other) {
            if (other != axis) {
                g *= inside[other];
            }
        }
        gradient[axis] = g;
    }
    gradient *= params.wall_fill;
    return (1.0 - kept) * params.wall_fill;
}

// The speed limit both integrate passes apply: v, at most max_speed long.
VEC clamp_speed(VEC v) {
    float speed = length(v);
    return speed > params.max_speed ? v * (params.max_speed / speed) : v;
}

// atomicMax on a word of the frame's statistics, taken only by a value above the word as read:
// one atomic per particle on the same word would serialise the pass. The word only grows, so a
// stale read costs an atomic, never a lost maximum. A macro: a function cannot take a buffer's
// word for an atomic.
#define RAISE_MAX(word, value)         \
    {                                  \
        uint value_ = (value);         \
        if (value_ > (word)) {         \
            atomicMax((word), value_); \
        }                              \
    }

// The end of a step for the particle in slot s of the neighbour-search order (both integrate
// passes): its new state into slot s, which packs the live particles at the front, or, where the
// state is not finite, its position at the step's start and no speed, counted.
void store_state(uint s, VEC x, VEC v, VEC start) {
    ids[s] = view_ids[s];
    if (any(isnan(x)) || any(isinf(x)) || any(isnan(v)) || any(isinf(v))) {
        positions[s] = STORE(start);
        velocities[s] = STORE(VEC(0.0));
        atomicAdd(stats.rejected, 1u);
        return;
    }
    positions[s] = STORE(x);
    velocities[s] = STORE(v);
    RAISE_MAX(stats.max_speed_bits, floatBitsToUint(length(v)));
}

// The pass that walks the cells writes each slot's list: every slot within h (s itself
// included), in visiting order, the first MAX_NEIGHBOURS of them; a slot with more, or whose
// walk was capped (`capped`: NEIGHBOUR_WALK_CAPPED), is counted.
void list_neighbour(uint s, uint j, inout uint listed) {
    if (listed < MAX_NEIGHBOURS) {
        neighbour_lists[listed * params.particle_count + s] = j;
    }
    listed += 1u;
}

void close_neighbour_list(uint s, uint listed, bool capped) {
    neighbour_counts[s] = min(listed, MAX_NEIGHBOURS);
    if (listed > MAX_NEIGHBOURS || capped) {
        atomicAdd(stats.list_overflows, 1u);
    }
}

#endif
