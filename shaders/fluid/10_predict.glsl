#version 450
#extension GL_GOOGLE_include_directive : require
// Step 1: external forces (gravity, the user's push/pull) and the predicted position that the
// density and force passes evaluate (seed section 2.2); then the hash's first step, a counting
// sort's count: the predicted position's cell and key, counted per key (the counts were cleared
// by the previous step's integrate pass). The counter's old value is the particle's arrival
// index within its key (in no fixed order: 60_reorder orders each run by id). A removed particle
// (NaN, from 05_remove, or outside open bounds) gets the key past the cells' instead, so the sort
// puts it after the live.
#include "../common.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= stored_count()) {
        return;
    }
    float dt = params.time_step;
    VEC x = LOAD(positions[i]);
    if (isnan(x.x) || (params.open_bounds != 0u && outside_bounds(x))) {
        cell_keys[i] = uvec2(REMOVED_KEY, atomicAdd(cell_count[REMOVED_KEY], 1u));
        return;
    }
    VEC a = params.gravity.AXES + interaction_acceleration(x);
    VEC v = LOAD(velocities[i]) + params.acceleration_scale * a * dt;
    VEC p = x + v * dt;
    velocities[i] = STORE(v);
    predicted[i] = STORE(p);
    IVEC cell = cell_of(p);
    uint key = cell_key(cell);
    uint arrival = atomicAdd(cell_count[key], 1u);
    cell_keys[i] = uvec2(key, arrival);
    cells[i] = STORE_CELL(cell);
}
