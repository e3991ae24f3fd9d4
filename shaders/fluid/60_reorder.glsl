#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2d: order each key's run by particle id (a particle's rank among the ids of its run), and
// gather the positions, predicted positions, velocities, ids and cells into that order, so
// neighbours that are close in space are close in memory and every float sum runs in a fixed
// order (the CPU's: its particles are in id order). The removed, past the live, are left out.
#include "../common.glsl"

void main() {
    uint arrival = gl_GlobalInvocationID.x;
    if (arrival >= stored_count()) {
        return;
    }
    uint from = arrival_ids[arrival];
    uvec2 entry = cell_keys[from];
    if (entry.x == REMOVED_KEY) {
        return;
    }
    uint id = ids[from];
    uint start = run_start(entry.x);
    uint count = cell_count[entry.x];
    // A run longer than a walk may visit (MAX_VISITED) keeps its arrival order: ranking it would
    // make this pass quadratic in its length (many particles in one cell). Its sums then run in
    // another order than the CPU's, and its walks are capped anyway.
    uint slot = arrival;
    if (count <= MAX_VISITED) {
        slot = start;
        for (uint t = start; t < start + count; ++t) {
            slot += ids[arrival_ids[t]] < id ? 1u : 0u;
        }
    }
    view_positions[slot] = positions[from];
    view_predicted[slot] = predicted[from];
    view_velocities[slot] = velocities[from];
    view_ids[slot] = id;
    view_cells[slot] = cells[from];
}
