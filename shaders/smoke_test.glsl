#version 450
#extension GL_GOOGLE_include_directive : require
// The foundation's smoke test: each element becomes value * 2 + index, which proves a dispatch
// ran over every element, in order, on the device.
#include "generated/layout.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;
layout(set = 0, binding = 0, std430) buffer Data { float values[]; };
layout(push_constant, std430) uniform Count { uint count; uint pad0; uint pad1; uint pad2; } push;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < push.count) {
        values[i] = values[i] * 2.0 + float(i);
    }
}
