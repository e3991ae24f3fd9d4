#version 450
#extension GL_GOOGLE_include_directive : require
// Render: write each particle's MultiMesh instance straight into the MultiMesh buffer on the GPU,
// coloured by speed. No CPU copy. Godot's layout with colours: a 2x4 (2D) or 3x4 (3D) row-major
// transform, then RGBA, then (3D) the custom data: the speed, the density over the rest density
// and two zeros; a particle is its position with a uniform scale. The budget's free slots
// (and a removed particle not yet packed out) are drawn at scale 0, transparent.
// The integrate passes leave slot i of the state as slot i of the last step's densities (both in
// that step's sorted order); a particle appended since has density 0 (07_append), and a frame
// without steps keeps both.
#include "../common.glsl"

layout(set = 0, binding = BINDING_INSTANCES, std430) writeonly buffer InstancesBuffer { float instances[]; };
layout(set = 0, binding = BINDING_GRADIENT, std430) readonly buffer GradientBuffer { vec4 gradient[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.particle_count) {
        return;
    }
    VEC x = LOAD(positions[i]);
    uint base = i * INSTANCE_FLOATS;
    if (i >= stored_count() || isnan(x.x)) {
        for (uint k = 0u; k < INSTANCE_FLOATS; ++k) {
            instances[base + k] = 0.0;
        }
        return;
    }
    float speed = length(LOAD(velocities[i]));
    float t = clamp(speed / max(params.speed_range, 1e-6), 0.0, 1.0);
    float at = t * float(GRADIENT_SAMPLES - 1);
    uint lo = uint(floor(at));
    uint hi = min(lo + 1u, uint(GRADIENT_SAMPLES - 1));
    vec4 colour = mix(gradient[lo], gradient[hi], at - float(lo));
    for (uint row = 0u; row < uint(DIM); ++row) {
        for (uint column = 0u; column < uint(DIM); ++column) {
            instances[base + row * 4u + column] = row == column ? params.particle_size : 0.0;
        }
        for (uint column = uint(DIM); column < 3u; ++column) {
            instances[base + row * 4u + column] = 0.0;
        }
        instances[base + row * 4u + 3u] = x[row];
    }
    base += uint(DIM) * 4u;
    instances[base + 0u] = colour.r;
    instances[base + 1u] = colour.g;
    instances[base + 2u] = colour.b;
    instances[base + 3u] = colour.a;
    float density = view_densities[i].x / max(params.target_density, MIN_DENSITY);
    for (uint k = 0u; k < INSTANCE_CUSTOM_FLOATS; ++k) {
        instances[base + 4u + k] = k == 0u ? speed : (k == 1u ? density : 0.0);
    }
}
