#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2d: where each key's run starts in the sorted entries.
#include "../common.glsl"

void main() {
    uint s = gl_GlobalInvocationID.x;
    if (s >= params.particle_count) {
        return;
    }
    uint key = sort_entries[s].x;
    if (s == 0u || key != sort_entries[s - 1u].x) {
        cell_start[key] = s;
    }
}
