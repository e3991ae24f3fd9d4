#version 450
#extension GL_GOOGLE_include_directive : require
// Position-based step 5: each particle's velocity is the distance it moved this step over dt.
#include "../common.glsl"

void main() {
    uint s = gl_GlobalInvocationID.x;
    if (s >= params.particle_count) {
        return;
    }
    velocities_next[s] = STORE((LOAD(view_predicted[s]) - LOAD(positions[view_ids[s]])) / params.time_step);
}
