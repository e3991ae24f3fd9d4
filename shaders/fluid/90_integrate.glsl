#version 450
#extension GL_GOOGLE_include_directive : require
// Step 5: clamp the speed, move (around the colliders, whose surfaces reflect and slow the
// velocity), and bounce off the tank walls losing part of the speed. A particle whose new
// state is not finite keeps its position and stops, and is counted.
#include "../common.glsl"
#if COLLIDERS
#include "../colliders.glsl"
#endif

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.particle_count) {
        return;
    }
    VEC v = clamp_speed(LOAD(velocities_next[i]));
    VEC x = LOAD(positions[i]) + v * params.time_step;
#if COLLIDERS
    x = constrain_move(LOAD(positions[i]), x, 0.0);
    v = respond(x, v);
#endif
    for (int axis = 0; axis < DIM; ++axis) {
        if (x[axis] < params.bounds_min[axis]) {
            x[axis] = params.bounds_min[axis];
            v[axis] = abs(v[axis]) * params.collision_damping;
        } else if (x[axis] > params.bounds_max[axis]) {
            x[axis] = params.bounds_max[axis];
            v[axis] = -abs(v[axis]) * params.collision_damping;
        }
    }
    store_state(i, x, v);
    clear_cell_counts(i);
}
