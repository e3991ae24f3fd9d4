#version 450
#extension GL_GOOGLE_include_directive : require
// Position-based step 5: viscosity (the seed's eq. 7 term, Jacobi), the colliders' bounce, the
// speed clamp, the walls' bounce, then the new state by slot of the neighbour-search order,
// which packs out the removed. A particle whose new state is not finite keeps its position at
// the step's start and stops, and is counted.
#define NEIGHBOURS_FROM_LIST 1
#include "../common.glsl"
#if COLLIDERS
#include "../colliders.glsl"
#endif

void main() {
    uint s = gl_GlobalInvocationID.x;
#if COLLIDERS
    // Before any thread returns: the walk over the colliders near the workgroup has barriers.
    bool running = s < live_count();
    VEC at = running ? LOAD(view_predicted[s]) : VEC(0.0);
    find_near_colliders(running, at, at, 2.0 * COLLIDER_MARGIN_FRACTION * params.smoothing_radius);
#endif
    if (s < params.particle_count) {
        finish_step(s);
    }
    if (s >= live_count()) {
        return;
    }
    VEC p = LOAD(view_predicted[s]);
    VEC v = LOAD(velocities_next[s]);
#if VISCOSITY
    float h = params.smoothing_radius;
    VEC viscosity = VEC(0.0);
    FOR_EACH_NEIGHBOUR(s, j)
        VEC offset = LOAD(view_predicted[j]) - p;
        float d2 = dot(offset, offset);
        if (j == s || d2 >= h * h) {
            continue;
        }
        viscosity += (LOAD(velocities_next[j]) - v) * poly6(sqrt(d2), h);
    END_FOR_EACH_NEIGHBOUR
    v += viscosity * (params.viscosity_strength * params.time_step);
#endif
#if COLLIDERS
    v = respond(p, v);
#endif
    // After the colliders' response, which can pass on a fast body's speed; the walls only slow.
    v = clamp_speed(v);
    for (int axis = 0; axis < DIM && params.open_bounds == 0u; ++axis) {
        bool outwards = (p[axis] <= params.bounds_min[axis] && v[axis] < 0.0)
            || (p[axis] >= params.bounds_max[axis] && v[axis] > 0.0);
        if (outwards) {
            v[axis] = -v[axis] * params.collision_damping;
        }
    }
    store_state(s, p, v, LOAD(view_positions[s]));
}
