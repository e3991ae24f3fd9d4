#version 450
#extension GL_GOOGLE_include_directive : require
// Step 3: density and near density at the predicted positions (seed eqs. 1 and 2), the particle
// itself included.
#include "../common.glsl"

void main() {
    uint s = gl_GlobalInvocationID.x;
    if (s >= params.particle_count) {
        return;
    }
    float h = params.smoothing_radius;
    vec2 p = view_predicted[s];
    float density = 0.0;
    float near_density = 0.0;
    FOR_EACH_NEIGHBOUR(s, j)
        vec2 offset = view_predicted[j] - p;
        float d2 = dot(offset, offset);
        if (d2 < h * h) {
            float d = sqrt(d2);
            density += spiky2(d, h);
#if NEAR_PRESSURE
            near_density += spiky3(d, h);
#endif
        }
    END_FOR_EACH_NEIGHBOUR
    view_densities[s] = vec2(density, near_density) * params.particle_mass;
}
