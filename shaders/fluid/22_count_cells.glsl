#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2b: each particle's cell and hash key, counted per key. The counter's old value is the
// particle's arrival index within its key (in no fixed order: 60_reorder orders each run by id).
#include "../common.glsl"

void main() {
    uint id = gl_GlobalInvocationID.x;
    if (id >= params.particle_count) {
        return;
    }
    IVEC cell = cell_of(LOAD(predicted[id]));
    uint key = cell_key(cell);
    uint arrival = atomicAdd(cell_count[key], 1u);
    cell_keys[id] = uvec2(key, arrival);
    cells[id] = STORE_CELL(cell);
}
