#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2c: each slot into its key's run, at its arrival index.
#include "../common.glsl"

void main() {
    uint id = gl_GlobalInvocationID.x;
    if (id >= stored_count()) {
        return;
    }
    uvec2 entry = cell_keys[id];
    arrival_ids[run_start(entry.x) + entry.y] = id;
}
