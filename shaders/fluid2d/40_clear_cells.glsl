#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2c: empty the hash table before the cell offsets are written.
#include "../common.glsl"

void main() {
    uint k = gl_GlobalInvocationID.x;
    if (k <= params.table_mask) {
        cell_start[k] = EMPTY_CELL;
    }
}
