#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2d: order each key's run by particle id (a particle's rank among the ids of its run), and
// gather the predicted positions, velocities, ids and cells into that order, so neighbours that
// are close in space are close in memory and every float sum runs in a fixed order.
#include "../common.glsl"

void main() {
    uint arrival = gl_GlobalInvocationID.x;
    if (arrival >= params.particle_count) {
        return;
    }
    uint id = arrival_ids[arrival];
    uvec2 entry = cell_keys[id];
    uint start = run_start(entry.x);
    uint end = start + cell_count[entry.x];
    uint slot = start;
    for (uint t = start; t < end; ++t) {
        slot += arrival_ids[t] < id ? 1u : 0u;
    }
    view_predicted[slot] = predicted[id];
    view_velocities[slot] = velocities[id];
    view_ids[slot] = id;
    view_cells[slot] = cells[id];
}
