#version 450
#extension GL_GOOGLE_include_directive : require
// Step 4: pressures (seed eqs. 3, 4), the symmetric shared-pressure force (eq. 5), acceleration
// (eq. 6) and viscosity (eq. 7), then the velocity update (eq. 8). Reads every velocity before
// any is written (Jacobi), so the result does not depend on thread order.
#define NEIGHBOURS_FROM_LIST 1
#include "../common.glsl"

float pressure(float density) {
    return params.pressure_multiplier * (density - params.target_density);
}

float near_pressure(float near_density) {
    return params.near_pressure_multiplier * near_density;
}

void main() {
    uint s = gl_GlobalInvocationID.x;
    if (s >= live_count()) {
        return;
    }
    float h = params.smoothing_radius;
    float coincident2 = (COINCIDENT_FRACTION * h) * (COINCIDENT_FRACTION * h);
    VEC p = LOAD(view_predicted[s]);
    VEC v = LOAD(view_velocities[s]);
    uint id = view_ids[s];
    vec2 own = view_densities[s];
    float own_pressure = pressure(own.x);
    float own_near_pressure = near_pressure(own.y);
    VEC force = VEC(0.0);
    VEC viscosity = VEC(0.0);
    FOR_EACH_NEIGHBOUR(s, j)
        VEC offset = LOAD(view_predicted[j]) - p;
        float d2 = dot(offset, offset);
        if (j == s || d2 >= h * h) {
            continue;
        }
        float d = sqrt(d2);
        VEC dir = pair_direction(id, view_ids[j], offset, d, d2, coincident2);
        vec2 other = view_densities[j];
        float shared_pressure = (own_pressure + pressure(other.x)) * 0.5;
        float push = spiky2_derivative(d, h) * shared_pressure;
#if NEAR_PRESSURE
        float shared_near_pressure = (own_near_pressure + near_pressure(other.y)) * 0.5;
        push += spiky3_derivative(d, h) * shared_near_pressure;
#endif
        force += dir * push;
#if VISCOSITY
        viscosity += (LOAD(view_velocities[j]) - v) * poly6(d, h);
#endif
    END_FOR_EACH_NEIGHBOUR
    float dt = params.time_step;
    VEC dv = params.acceleration_scale * force / max(own.x, MIN_DENSITY) + params.viscosity_strength * viscosity;
    velocities_next[s] = STORE(v + dv * dt);
    // The whole acceleration of the step, gravity and the interaction included, for the adaptive
    // bound.
    VEC body = params.gravity.AXES + interaction_acceleration(LOAD(view_positions[s]));
    float total = length(dv + params.acceleration_scale * body);
    if (!isnan(total)) {
        RAISE_MAX(stats.max_acceleration_bits, floatBitsToUint(total));
    }
}
