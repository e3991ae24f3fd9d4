#version 450
#extension GL_GOOGLE_include_directive : require
// Position-based step 4 (one per iteration): move each particle by its own and its neighbours'
// multipliers (capped in pass 72, so each pair's correction stays antisymmetric) and away from
// each neighbour closer than min_pair_distance by PAIR_OVERLAP_SHARE of the overlap, at most
// MAX_CORRECTION_FRACTION h (a safety net), into the other buffer (Jacobi: every particle reads
// the same iterate), kept inside the tank and out of the colliders (swept from the step's
// start; what a collider takes from the move is momentum its body gets). The last iteration's
// (LAST_ITERATION) also gives each particle its velocity: the distance it moved this step over
// dt. With ERROR_CONTROL, once 76_pbf_converged found the step's compression within
// max_density_error, the pass moves nothing: it only keeps the iterate inside the tank and out of
// the colliders (which changes nothing after a correction that did).
#define NEIGHBOURS_FROM_LIST 1
#include "../common.glsl"
#if COLLIDERS
#include "../colliders.glsl"
#endif
#ifndef LAST_ITERATION
#define LAST_ITERATION 0
#endif

void main() {
    uint s = gl_GlobalInvocationID.x;
#if COLLIDERS
    // Before any thread returns: the walk over the colliders near the workgroup has barriers.
    // The move is swept from the step's start to within a correction of the iterate (a slide
    // stays within the move's length of it), and the colliders' density term reaches h.
    bool running = s < live_count();
    VEC start = running ? LOAD(view_positions[s]) : VEC(0.0);
    VEC at = running ? LOAD(view_predicted[s]) : VEC(0.0);
    float reach = (1.0 + 2.0 * MAX_CORRECTION_FRACTION + COLLIDER_MARGIN_FRACTION) * params.smoothing_radius;
    find_near_colliders(running, start, at, reach + length(at - start));
#endif
    if (s >= live_count()) {
        return;
    }
    float h = params.smoothing_radius;
    float coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
    float scale = params.particle_mass / max(params.target_density, MIN_DENSITY);
    VEC p = LOAD(view_predicted[s]);
    uint id = view_ids[s];
    float own_lambda = view_lambdas[s];
    VEC dp = VEC(0.0);
#if COLLIDERS
    float momentum = params.particle_mass / params.time_step;
#endif
#if ERROR_CONTROL
    bool project = convergence.converged == 0u;
#else
    const bool project = true;
#endif
    if (project) {
        FOR_EACH_NEIGHBOUR(s, j)
            VEC offset = LOAD(view_predicted[j]) - p;
            float d2 = dot(offset, offset);
            if (j == s || d2 >= h * h) {
                continue;
            }
            float d = sqrt(d2);
            VEC dir = pair_direction(id, view_ids[j], offset, d, d2, coincident2);
            dp -= dir * ((own_lambda + view_lambdas[j]) * scale * spiky2_derivative(d, h));
            if (d < params.min_pair_distance) {
                dp -= dir * (PAIR_OVERLAP_SHARE * (params.min_pair_distance - d));
            }
        END_FOR_EACH_NEIGHBOUR
        // The tank's walls' part of the constraint: lambda times its gradient, away from them.
        VEC walls_gradient;
        tank_walls(p, walls_gradient);
        dp += walls_gradient * own_lambda;
#if COLLIDERS
        // The colliders' part of the constraint: lambda times its gradient, away from each wall.
        // What a wall pushes the particle by, the particle pushes it back.
        FOR_EACH_NEAR_COLLIDER(k)
            VEC gradient;
            if (wall_term(k, p, gradient) > 0.0) {
                VEC push = gradient * own_lambda;
                dp += push;
                push_body(k, p, push * -momentum);
            }
        END_FOR_EACH_NEAR_COLLIDER
#endif
    }
    float len = length(dp);
    float max_correction = MAX_CORRECTION_FRACTION * h;
    float kept = len > max_correction ? max_correction / len : 1.0;
    dp *= kept;
    VEC corrected = clamp_to_bounds(p + dp);
#if COLLIDERS
    // A capped correction pushed the walls by only `kept` of that: the rest goes back (the walls
    // are visited again only then, which is rare).
    if (kept < 1.0) {
        FOR_EACH_NEAR_COLLIDER(k)
            VEC gradient;
            if (wall_term(k, p, gradient) > 0.0) {
                push_body(k, p, gradient * (own_lambda * (1.0 - kept) * momentum));
            }
        END_FOR_EACH_NEAR_COLLIDER
    }
    corrected = constrain_move(LOAD(view_positions[s]), corrected, momentum);
#endif
    view_corrected[s] = STORE(corrected);
#if LAST_ITERATION
    velocities_next[s] = STORE((corrected - LOAD(view_positions[s])) / params.time_step);
#endif
}
