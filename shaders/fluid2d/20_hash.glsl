#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2a: the hash key of each particle's cell, paired with its id for the sort. Slots past the
// particle count pad the sort to a power of two and sort last.
#include "../common.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.sort_count) {
        return;
    }
    sort_entries[i] = i < params.particle_count
        ? uvec2(cell_key(cell_of(predicted[i])), i)
        : uvec2(0xFFFFFFFFu, 0xFFFFFFFFu);
}
