#version 450
#extension GL_GOOGLE_include_directive : require
// Before a frame's steps, when particles were added: each new particle takes the next free slot
// from the population's counter, or, when the budget is full, is dropped and counted. The slot
// order does not matter: the next step's sort orders every cell's particles by id.
#include "../common.glsl"

layout(set = 0, binding = BINDING_APPENDED, std430) readonly buffer AppendedBuffer { STORED_VEC appended[]; };
layout(push_constant, std430) uniform Batch { BatchBlock batch; };

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k >= batch.count) {
        return;
    }
    if (k == 0u) {
        atomicAdd(population.added, batch.count);
    }
    uint slot = atomicAdd(population.count, 1u);
    if (slot >= params.particle_count) {
        atomicAdd(population.dropped, 1u);
        return;
    }
    positions[slot] = appended[2u * k];
    predicted[slot] = appended[2u * k];
    velocities[slot] = appended[2u * k + 1u];
    ids[slot] = batch.first_id + k;
}
