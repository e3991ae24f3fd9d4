#version 450
#extension GL_GOOGLE_include_directive : require
// Position-based step 3 (one per iteration): density at the current iterate (seed eq. 1) and the
// density constraint's multiplier lambda = -C / (sum |grad C|^2 + relaxation), with
// C = max(density / rest density - 1, 0): only compression is corrected; at most
// MAX_PROJECTION_FRACTION h / |grad C|, which keeps the pairs' corrections antisymmetric. The
// first iteration walks the cells and writes each slot's neighbour list; later ones
// (NEIGHBOURS_FROM_LIST) walk the lists. A tank wall or a collider within h fills the part of
// the neighbourhood it takes, as fluid at rest would (its weight beyond the wall). With
// ERROR_CONTROL each workgroup sums its C for 76_pbf_converged, and a later iteration of a
// step that has converged does nothing.
#include "../common.glsl"
#if COLLIDERS
#include "../colliders.glsl"
#endif
#if ERROR_CONTROL
#include "../reduce.glsl"
#endif

// The constraint of slot s: writes its density and lambda and returns C.
float constrain(uint s) {
    float h = params.smoothing_radius;
    float coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
    float rest = max(params.target_density, MIN_DENSITY);
    float scale = params.particle_mass / rest;
    VEC p = LOAD(view_predicted[s]);
    uint id = view_ids[s];
    float density = 0.0;
    VEC own_gradient = VEC(0.0);
    float squares = 0.0;
    uint listed = 0u;
    FOR_EACH_NEIGHBOUR(s, j)
        VEC offset = LOAD(view_predicted[j]) - p;
        float d2 = dot(offset, offset);
        if (d2 >= h * h) {
            continue;
        }
#if !NEIGHBOURS_FROM_LIST
        list_neighbour(s, j, listed);
#endif
        float d = sqrt(d2);
        density += spiky2(d, h);
        if (j != s) {
            VEC dir = pair_direction(id, view_ids[j], offset, d, d2, coincident2);
            float g = scale * spiky2_derivative(d, h);
            own_gradient -= dir * g;
            squares += g * g;
        }
    END_FOR_EACH_NEIGHBOUR
#if !NEIGHBOURS_FROM_LIST
    close_neighbour_list(s, listed, NEIGHBOUR_WALK_CAPPED);
#endif
    density *= params.particle_mass;
    VEC walls_gradient;
    density += rest * tank_walls(p, walls_gradient);
    own_gradient += walls_gradient;
#if COLLIDERS
    FOR_EACH_NEAR_COLLIDER(k)
        VEC gradient;
        density += rest * wall_term(k, p, gradient);
        own_gradient += gradient;
    END_FOR_EACH_NEAR_COLLIDER
#endif
    float c = max(density / rest - 1.0, 0.0);
    view_densities[s] = vec2(density, 0.0);
    float gradient_squares = squares + dot(own_gradient, own_gradient);
    float lambda = -c / (gradient_squares + params.relaxation);
    // A gradient of 0 moves nothing: no cap.
    if (gradient_squares > 0.0) {
        lambda = max(lambda, -MAX_PROJECTION_FRACTION * h * inversesqrt(gradient_squares));
    }
    view_lambdas[s] = lambda;
    return c;
}

void main() {
#if ERROR_CONTROL && NEIGHBOURS_FROM_LIST
    // The same word for every thread: the whole workgroup returns, before any barrier.
    if (convergence.converged != 0u) {
        return;
    }
#endif
    uint s = gl_GlobalInvocationID.x;
    bool running = s < live_count();
#if COLLIDERS
    // Every thread: the walk over the colliders near the workgroup has barriers.
    VEC at = running ? LOAD(view_predicted[s]) : VEC(0.0);
    find_near_colliders(running, at, at, params.smoothing_radius);
#endif
    float c = running ? constrain(s) : 0.0;
#if ERROR_CONTROL
    float total = workgroup_sum(c);
    if (gl_LocalInvocationID.x == 0u) {
        error_partials[gl_WorkGroupID.x] = total;
    }
#endif
}
