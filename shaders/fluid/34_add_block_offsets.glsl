#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2c: each key's run start, made absolute by adding its block's offset.
#include "../common.glsl"

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k <= params.table_mask) {
        cell_start[k] += block_totals[k / SCAN_BLOCK];
    }
}
