#version 450
#extension GL_GOOGLE_include_directive : require
// Before a frame's steps, when particles were added: each new particle takes the next free slot
// from the population's counter, or, when the budget is full or it lies closer than the batch's
// `apart` to the water, is dropped and counted. The slot order does not matter: the next step's
// sort orders every cell's particles by id.
#include "../common.glsl"

layout(set = 0, binding = BINDING_APPENDED, std430) readonly buffer AppendedBuffer { STORED_VEC appended[]; };
layout(push_constant, std430) uniform Batch { BatchBlock batch; };

// Whether a live particle lies closer than the batch's `apart` (at most h, a cell) to x: a walk
// over the cells around x as the last step's sort left them (a run ends where the next key's
// begins: the step cleared the counts), reading the particles where that step left them. Before
// the first step every run is empty; particles appended since the last step are not in them.
bool near_water(VEC x) {
    float apart2 = batch.apart * batch.apart;
    uint hashed = min(run_start(REMOVED_KEY), params.particle_count);
    IVEC centre = cell_of(x);
    bool dense = params.grid_size.x != 0u;
    uint visited = 0u;
#if DIM == 3
    for (int oz = -1; oz <= 1; ++oz)
#endif
    for (int oy = -1; oy <= 1; ++oy) {
        for (int ox = -1; ox <= 1; ++ox) {
#if DIM == 3
            IVEC cell = centre + ivec3(ox, oy, oz);
#else
            IVEC cell = centre + ivec2(ox, oy);
#endif
            if (dense && (any(lessThan(cell, grid_min())) || any(greaterThan(cell, grid_max())))) {
                continue;
            }
            uint key = cell_key(cell);
            uint end = min(run_start(key + 1u), hashed);
            for (uint j = run_start(key); j < end && visited < MAX_VISITED; ++j, ++visited) {
                VEC offset = LOAD(positions[j]) - x;
                if (dot(offset, offset) < apart2) {
                    return true;
                }
            }
        }
    }
    return false;
}

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= batch.count) {
        return;
    }
    if (k == 0u) {
        atomicAdd(population.added, batch.count);
    }
    STORED_VEC x = appended[2u * (batch.first + k)];
    if (batch.apart > 0.0 && near_water(LOAD(x))) {
        atomicAdd(population.dropped, 1u);
        return;
    }
    uint slot = atomicAdd(population.count, 1u);
    if (slot >= params.particle_count) {
        atomicAdd(population.dropped, 1u);
        return;
    }
    positions[slot] = x;
    predicted[slot] = x;
    velocities[slot] = appended[2u * (batch.first + k) + 1u];
    ids[slot] = batch.first_id + k;
    // Not measured yet: the slot's density is a removed particle's, or none.
    view_densities[slot] = vec2(0.0);
}
