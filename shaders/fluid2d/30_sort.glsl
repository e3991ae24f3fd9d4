#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2b: one compare-exchange stage of a bitonic sort of (key, id), ascending. Sorting by id
// within a key makes the neighbour order, and so every float sum, deterministic.
#include "../common.glsl"

layout(push_constant, std430) uniform SortStage {
    uint block; // size of the bitonic sequences being merged
    uint span; // distance between compared elements
    uint pad0;
    uint pad1;
} stage;

bool entry_less(uvec2 a, uvec2 b) {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

void main() {
    uint t = gl_GlobalInvocationID.x;
    if (t >= params.sort_count / 2u) {
        return;
    }
    uint i = 2u * stage.span * (t / stage.span) + t % stage.span;
    uint l = i + stage.span;
    bool ascending = (i & stage.block) == 0u;
    uvec2 a = sort_entries[i];
    uvec2 b = sort_entries[l];
    if (entry_less(b, a) == ascending) {
        sort_entries[i] = b;
        sort_entries[l] = a;
    }
}
