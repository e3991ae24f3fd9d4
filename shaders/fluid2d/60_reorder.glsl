#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2e: gather predicted positions and velocities into sorted order, so neighbours that are
// close in space are close in memory.
#include "../common.glsl"

void main() {
    uint s = gl_GlobalInvocationID.x;
    if (s >= params.particle_count) {
        return;
    }
    uint id = sort_entries[s].y;
    view_predicted[s] = predicted[id];
    view_velocities[s] = velocities[id];
    view_ids[s] = id;
}
