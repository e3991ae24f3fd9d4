#version 450
#extension GL_GOOGLE_include_directive : require
// Step 3: density and near density at the predicted positions (seed eqs. 1 and 2), the particle
// itself included, walking the cells; and each slot's neighbour list, which the force pass walks.
#include "../common.glsl"

void main() {
    uint s = gl_GlobalInvocationID.x;
    if (s >= live_count()) {
        return;
    }
    float h = params.smoothing_radius;
    VEC p = LOAD(view_predicted[s]);
    float density = 0.0;
    float near_density = 0.0;
    uint listed = 0u;
    FOR_EACH_NEIGHBOUR(s, j)
        VEC offset = LOAD(view_predicted[j]) - p;
        float d2 = dot(offset, offset);
        if (d2 < h * h) {
            list_neighbour(s, j, listed);
            float d = sqrt(d2);
            density += spiky2(d, h);
#if NEAR_PRESSURE
            near_density += spiky3(d, h);
#endif
        }
    END_FOR_EACH_NEIGHBOUR
    close_neighbour_list(s, listed, NEIGHBOUR_WALK_CAPPED);
    view_densities[s] = vec2(density, near_density) * params.particle_mass;
}
