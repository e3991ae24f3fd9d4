#version 450
#extension GL_GOOGLE_include_directive : require
// Step 5: clamp the speed, move (around the colliders, whose surfaces reflect and slow the
// velocity), and bounce off the tank walls losing part of the speed; the new state by slot of
// the neighbour-search order, which packs out the removed. A particle whose new state is not
// finite keeps its position and stops, and is counted.
#include "../common.glsl"
#if COLLIDERS
#include "../colliders.glsl"
#endif

void main() {
    uint s = gl_GlobalInvocationID.x;
    bool running = s < live_count();
    VEC v = running ? clamp_speed(LOAD(velocities_next[s])) : VEC(0.0);
    VEC start = running ? LOAD(view_positions[s]) : VEC(0.0);
    VEC x = start + v * params.time_step;
#if COLLIDERS
    // Before any thread returns: the walk over the colliders near the workgroup has barriers.
    // A slide after a contact stays within the rest of the move.
    float margin = COLLIDER_MARGIN_FRACTION * params.smoothing_radius;
    find_near_colliders(running, start, x, length(x - start) + 2.0 * margin);
#endif
    if (s < params.particle_count) {
        finish_step(s);
    }
    if (!running) {
        return;
    }
#if COLLIDERS
    x = constrain_move(start, x, 0.0);
    // Clamped again after the response, which can pass on a fast body's speed.
    v = clamp_speed(respond(x, v));
#endif
    for (int axis = 0; axis < DIM && params.open_bounds == 0u; ++axis) {
        if (x[axis] < params.bounds_min[axis]) {
            x[axis] = params.bounds_min[axis];
            v[axis] = abs(v[axis]) * params.collision_damping;
        } else if (x[axis] > params.bounds_max[axis]) {
            x[axis] = params.bounds_max[axis];
            v[axis] = -abs(v[axis]) * params.collision_damping;
        }
    }
    store_state(s, x, v, start);
}
