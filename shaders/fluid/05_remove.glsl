#version 450
#extension GL_GOOGLE_include_directive : require
// Before a frame's steps, when shapes or ids were given to remove particles by: every particle
// whose position is inside one of the shapes (a signed distance below 0, as the CPU's
// Collider::distance), or whose id is in one of the ranges (those whose lifetime is over), is
// marked removed (NaN) and counted for the first such entry (a drain's tally), and the next
// step's sort puts it past the live ones. Shapes here use no collider table (balls, boxes,
// capsules, cylinders and half spaces).
#include "../common.glsl"
#include "../colliders.glsl"

layout(set = 0, binding = BINDING_REMOVALS, std430) buffer RemovalsBuffer {
    uint removed_by[MAX_REMOVAL_SHAPES];
    uvec2 removed_ids[MAX_REMOVAL_SHAPES];
    ColliderBlock removals[];
};
layout(push_constant, std430) uniform Batch { BatchBlock batch; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= stored_count()) {
        return;
    }
    VEC x = LOAD(positions[i]);
    // Removed earlier and not packed out yet: counted then.
    if (isnan(x.x)) {
        return;
    }
    for (uint k = 0u; k < batch.count; ++k) {
        ColliderBlock c = removals[k];
        if (shape_distance(c, rotate_by(c.rotation, x - c.centre.AXES, true)) < 0.0) {
            positions[i] = STORE(VEC(uintBitsToFloat(0x7fc00000u)));
            atomicAdd(removed_by[k], 1u);
            return;
        }
    }
    uint id = ids[i];
    for (uint r = 0u; r < batch.ranges; ++r) {
        if (id >= removed_ids[r].x && id < removed_ids[r].y) {
            positions[i] = STORE(VEC(uintBitsToFloat(0x7fc00000u)));
            atomicAdd(removed_by[batch.count + r], 1u);
            return;
        }
    }
}
