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
    VEC x = LOAD(positions[i]);
    VEC a = params.gravity.AXES + interaction_acceleration(x);
    VEC v = LOAD(velocities[i]) + params.acceleration_scale * a * dt;
    velocities[i] = STORE(v);
    predicted[i] = STORE(x + v * dt);
}
