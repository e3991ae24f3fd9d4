#version 450
#extension GL_GOOGLE_include_directive : require
// Surface passes 2 and 3, one thread per pixel: a bilateral filter of the fluid's view depth,
// twice (the splat's depth bits into depth_a, then depth_a into depth_b). A neighbour counts by
// its distance on screen and by how far its depth is from this pixel's, and pixels without fluid
// do not count at all: the spheres' bumps even out, while the silhouette against what is behind
// and the edges between bodies at different depths stay sharp. The taps are a 9 x 9 grid spread
// over the filter's reach: a square kernel, without the streaks of a separable one.
#include "common_3d.glsl"

layout(push_constant, std430) uniform Round { SmoothRound pass; };

const int TAPS = 4;  // each side of the centre, on each axis

float source_depth(ivec2 q) {
    uint p = uint(q.y) * uint(params.size.x) + uint(q.x);
    if (pass.mode == 0u) {
        uint bits = depth_bits[p];
        return bits == 0u ? 0.0 : uintBitsToFloat(~bits);
    }
    return depth_a[p];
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
        float reach = clamp(params.filter_pixels, 1.0, 16.0);
        float spacing = max(reach / float(TAPS), 1.0);
        float sigma = max(reach * 0.5, 0.5);
        float sum = 0.0;
        float weights = 0.0;
        for (int ky = -TAPS; ky <= TAPS; ++ky) {
            for (int kx = -TAPS; kx <= TAPS; ++kx) {
                vec2 offset = vec2(kx, ky) * spacing;
                ivec2 n = q + ivec2(round(offset));
                if (n.x < 0 || n.y < 0 || n.x >= int(params.size.x) || n.y >= int(params.size.y)) {
                    continue;
                }
                float d = source_depth(n);
                if (d <= 0.0) {
                    continue;
                }
                float dz = (d - centre) / params.filter_depth;
                float w = exp(-0.5 * dot(offset, offset) / (sigma * sigma) - 0.693 * dz * dz);
                sum += d * w;
                weights += w;
            }
        }
        result = sum / weights;
    }
    if (pass.mode == 0u) {
        depth_a[p] = result;
    } else {
        depth_b[p] = result;
    }
}
