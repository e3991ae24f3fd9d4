#version 450
#extension GL_GOOGLE_include_directive : require
// Render: write each particle's MultiMesh instance (Godot's 2D layout: a 2x4 transform, then
// RGBA) straight into the MultiMesh buffer on the GPU, coloured by speed. No CPU copy.
#include "../common.glsl"

layout(set = 0, binding = BINDING_INSTANCES, std430) writeonly buffer InstancesBuffer { float instances[]; };
layout(set = 0, binding = BINDING_GRADIENT, std430) readonly buffer GradientBuffer { vec4 gradient[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.particle_count) {
        return;
    }
    vec2 x = positions[i];
    float size = params.particle_size;
    float t = clamp(length(velocities[i]) / max(params.speed_range, 1e-6), 0.0, 1.0);
    float at = t * float(GRADIENT_SAMPLES - 1);
    uint lo = uint(floor(at));
    uint hi = min(lo + 1u, uint(GRADIENT_SAMPLES - 1));
    vec4 colour = mix(gradient[lo], gradient[hi], at - float(lo));
    uint base = i * INSTANCE_FLOATS_2D;
    instances[base + 0u] = size;
    instances[base + 1u] = 0.0;
    instances[base + 2u] = 0.0;
    instances[base + 3u] = x.x;
    instances[base + 4u] = 0.0;
    instances[base + 5u] = size;
    instances[base + 6u] = 0.0;
    instances[base + 7u] = x.y;
    instances[base + 8u] = colour.r;
    instances[base + 9u] = colour.g;
    instances[base + 10u] = colour.b;
    instances[base + 11u] = colour.a;
}
