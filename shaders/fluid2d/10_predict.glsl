#version 450
#extension GL_GOOGLE_include_directive : require
// Step 1: external forces (gravity, the user's push/pull) and the predicted position that the
// density and force passes evaluate (seed section 2.2).
#include "../common.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.particle_count) {
        return;
    }
    float dt = params.time_step;
    vec2 x = positions[i];
    vec2 a = params.gravity + interaction_acceleration(x);
    vec2 v = velocities[i] + params.acceleration_scale * a * dt;
    velocities[i] = v;
    predicted[i] = x + v * dt;
}
