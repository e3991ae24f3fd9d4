#version 450
#extension GL_GOOGLE_include_directive : require
// Surface passes 2 to 5, one thread per pixel: a narrow-range filter of the fluid's view depth
// (after Truong and Yuksel 2018), separable, along the rows then the columns, twice. Along its
// axis a pixel takes the Gaussian-weighted neighbours whose depth lies within filter_range of
// its own (further ones are another surface: a silhouette or a body behind stays sharp; pixels
// without fluid do not count) and fits them with a line, whose value at the pixel is the
// result: the spheres' bumps even out, while a plane, tilted or cut by a silhouette that leaves
// only one side of the kernel, stays where it is (a weighted mean would pull its edge). The
// thickness is blurred by the same Gaussian over every neighbour with fluid: summed chords
// through a lattice of spheres otherwise show the lattice's rows.
#include "common_3d.glsl"

layout(push_constant, std430) uniform Round { SmoothRound pass; };

// The kernel's half-width cap, in pixels (twice the Gaussian's width).
const int MAX_TAPS = 24;

// (view depth, thickness) of pixel p in this round's source.
vec2 source_pixel(uint p) {
    if (pass.source == 0u) {
        uint bits = depth_bits[p];
        return bits == 0u ? vec2(0.0) : vec2(uintBitsToFloat(~bits), float(thickness[p]) / CHORD_UNITS * params.radius);
    }
    return pass.source == 1u ? depth_a[p] : depth_b[p];
}

void main() {
    ivec2 q = thread_pixel();
    if (q.x < 0) {
        return;
    }
    uint width = uint(params.size.x);
    uint p = uint(q.y) * width + uint(q.x);
    vec2 here = source_pixel(p);
    float centre = here.x;
    vec2 result = vec2(0.0);
    if (centre > 0.0) {
        // The Gaussian's width in pixels at this pixel's depth.
        float scale = params.projection[1][1] * 0.5 * params.size.y;
        float distance = params.projection[3][3] == 0.0 ? centre : 1.0;
        float sigma = clamp(params.filter_sigma * scale / distance, 0.5, float(MAX_TAPS) * 0.5);
        int taps = int(ceil(2.0 * sigma));
        ivec2 step = pass.axis == 0u ? ivec2(1, 0) : ivec2(0, 1);
        int limit = pass.axis == 0u ? int(params.size.x) : int(params.size.y);
        int at = pass.axis == 0u ? q.x : q.y;
        // Weighted sums of 1, k, k^2, depth and k * depth (depth relative to the centre's) over
        // the range; of 1 and thickness over every pixel with fluid.
        float w0 = 1.0, wk = 0.0, wkk = 0.0, wd = 0.0, wkd = 0.0;
        float t0 = 1.0, tt = here.y;
        for (int k = -taps; k <= taps; ++k) {
            if (k == 0 || at + k < 0 || at + k >= limit) {
                continue;
            }
            ivec2 n = q + step * k;
            vec2 there = source_pixel(uint(n.y) * width + uint(n.x));
            if (there.x <= 0.0) {
                continue;
            }
            float w = exp(-0.5 * float(k * k) / (sigma * sigma));
            t0 += w;
            tt += w * there.y;
            float dz = there.x - centre;
            if (abs(dz) > params.filter_range) {
                continue;
            }
            w0 += w;
            wk += w * float(k);
            wkk += w * float(k * k);
            wd += w * dz;
            wkd += w * float(k) * dz;
        }
        // The weighted least-squares line through the samples, at k = 0; the mean where they do
        // not fix a slope (all on one pixel).
        float mean_k = wk / w0;
        float variance = wkk / w0 - mean_k * mean_k;
        float mean_d = wd / w0;
        float slope = variance > 1e-3 ? (wkd / w0 - mean_k * mean_d) / variance : 0.0;
        // A fitted line cannot reach outside the range it was fitted in.
        result.x = centre + clamp(mean_d - slope * mean_k, -params.filter_range, params.filter_range);
        result.y = tt / t0;
    }
    if (pass.source == 1u) {
        depth_b[p] = result;
    } else {
        depth_a[p] = result;
    }
}
