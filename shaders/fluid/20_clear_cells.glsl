#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2a (hash, a counting sort): empty the per-key particle counts.
#include "../common.glsl"

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k <= params.table_mask) {
        cell_count[k] = 0u;
    }
}
