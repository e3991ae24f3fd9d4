#version 450
#extension GL_GOOGLE_include_directive : require
// Before a frame's steps, when shapes were given to remove particles in: every particle whose
// position is inside one of them (a signed distance below 0, as the CPU's Collider::distance) is
// marked removed (NaN) and counted for the first such shape (a drain's tally), and the next
// step's sort puts it past the live ones. Shapes here use no collider table (balls, boxes,
// capsules, cylinders and half spaces).
#include "../common.glsl"
#include "../colliders.glsl"

layout(set = 0, binding = BINDING_REMOVALS, std430) buffer RemovalsBuffer {
    uint removed_by[MAX_REMOVAL_SHAPES];
    ColliderBlock removals[];
};
layout(push_constant, std430) uniform Batch { BatchBlock batch; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= stored_count()) {
        return;
    }
    VEC x = LOAD(positions[i]);
    for (uint k = 0u; k < batch.count; ++k) {
        ColliderBlock c = removals[k];
        if (shape_distance(c, rotate_by(c.rotation, x - c.centre.AXES, true)) < 0.0) {
            positions[i] = STORE(VEC(uintBitsToFloat(0x7fc00000u)));
            atomicAdd(removed_by[k], 1u);
            return;
        }
    }
}
