#version 450
#extension GL_GOOGLE_include_directive : require
// Surface passes 2 to 5, one thread per pixel: a separable bilateral filter of the fluid's view
// depth, in rounds of horizontal (from the splat's depth bits, or from depth_b, into depth_a)
// then vertical (depth_a into depth_b). A neighbour counts by its distance on screen and by how far its depth is from this
// pixel's, and pixels without fluid do not count at all: the surface is smoothed, and its
// silhouette against what is behind stays sharp.
#include "common_3d.glsl"

layout(local_size_x = 64) in;

layout(push_constant, std430) uniform Pass {
    // 0: horizontal, from depth_bits; 1: vertical, from depth_a; 2: horizontal, from depth_b.
    uint mode;
    uint pad0;
    uint pad1;
    uint pad2;
} pass;

float source_depth(ivec2 q) {
    uint p = uint(q.y) * uint(params.size.x) + uint(q.x);
    if (pass.mode == 0u) {
        uint bits = depth_bits[p];
        return bits == 0u ? 0.0 : uintBitsToFloat(~bits);
    }
    return pass.mode == 1u ? depth_a[p] : depth_b[p];
}

void main() {
    ivec2 q = thread_pixel();
    if (q.x < 0) {
        return;
    }
    uint p = uint(q.y) * uint(params.size.x) + uint(q.x);
    float centre = source_depth(q);
    float result = 0.0;
    if (centre > 0.0) {
        ivec2 step = pass.mode == 1u ? ivec2(0, 1) : ivec2(1, 0);
        int reach = int(clamp(params.filter_pixels, 1.0, 16.0));
        float sigma = max(params.filter_pixels * 0.5, 0.5);
        float sum = 0.0;
        float weights = 0.0;
        for (int k = -reach; k <= reach; ++k) {
            ivec2 n = q + step * k;
            if (n.x < 0 || n.y < 0 || n.x >= int(params.size.x) || n.y >= int(params.size.y)) {
                continue;
            }
            float d = source_depth(n);
            if (d <= 0.0) {
                continue;
            }
            float dz = (d - centre) / params.filter_depth;
            float w = exp(-0.5 * float(k * k) / (sigma * sigma) - 0.693 * dz * dz);
            sum += d * w;
            weights += w;
        }
        result = sum / weights;
    }
    if (pass.mode != 1u) {
        depth_a[p] = result;
    } else {
        depth_b[p] = result;
    }
}
