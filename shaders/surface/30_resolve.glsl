#version 450
#extension GL_GOOGLE_include_directive : require
// Surface pass 6, one thread per pixel: the filtered depth and thickness (view units) and the
// mean speed colour and foam (packed RGBA8 in a float's bits) into the texture the node's composite
// material reads, and the view-space normal of the filtered depth, at this resolution, into the
// normals texture; zeros where there is no fluid.
#include "common_3d.glsl"

layout(set = 0, binding = SURFACE_BINDING_IMAGE, rgba32f) writeonly uniform image2D fluid;
layout(set = 0, binding = SURFACE_BINDING_NORMALS, rgba16f) writeonly uniform image2D normals;

float filtered(ivec2 q) {
    if (q.x < 0 || q.y < 0 || q.x >= int(params.size.x) || q.y >= int(params.size.y)) {
        return 0.0;
    }
    return depth_b[uint(q.y) * uint(params.size.x) + uint(q.x)].x;
}

// The view-space point on pixel q's ray at view depth `depth`.
vec3 view_point(ivec2 q, float depth) {
    vec3 origin, direction;
    pixel_ray(vec2(q) + 0.5, origin, direction);
    return origin + direction * (depth / -direction.z);
}

void main() {
    ivec2 q = thread_pixel();
    if (q.x < 0) {
        return;
    }
    uint p = uint(q.y) * uint(params.size.x) + uint(q.x);
    float depth = depth_b[p].x;
    if (depth <= 0.0) {
        imageStore(fluid, q, vec4(0.0));
        imageStore(normals, q, vec4(0.0));
        return;
    }
    vec3 centre = view_point(q, depth);
    // Each axis's difference towards the neighbour nearer in depth (the other may be across an
    // edge); none where neither has fluid.
    vec3 axes[2];
    for (int a = 0; a < 2; a++) {
        ivec2 step = a == 0 ? ivec2(1, 0) : ivec2(0, 1);
        float after = filtered(q + step);
        float before = filtered(q - step);
        bool use_after = after > 0.0 && (before <= 0.0 || abs(after - depth) <= abs(before - depth));
        if (use_after) {
            axes[a] = view_point(q + step, after) - centre;
        } else if (before > 0.0) {
            axes[a] = centre - view_point(q - step, before);
        } else {
            axes[a] = vec3(0.0);
        }
    }
    // Rows run down the screen: (right x down) points away from the camera.
    vec3 origin, ray;
    pixel_ray(vec2(q) + 0.5, origin, ray);
    vec3 n = cross(axes[1], axes[0]);
    n = length(n) > 0.0 ? normalize(n) : -ray;
    if (dot(n, ray) > 0.0) {
        n = -n;
    }
    float chord = float(thickness[p]);
    uint at = p * COLOUR_SUMS;
    vec4 sums = vec4(colour_sums[at], colour_sums[at + 1u], colour_sums[at + 2u], colour_sums[at + 3u]);
    vec4 mean = sums / max(chord, 1.0);
    // The top byte (the "alpha") holds the foam as 0x40 + 60 x foam: from 0x40 to 0x7C it keeps
    // the float's exponent normal, never a NaN or a denormal that a device could flush or
    // canonicalise.
    float packed = uintBitsToFloat(packUnorm4x8(vec4(mean.rgb, (64.0 + 60.0 * mean.a) / 255.0)));
    imageStore(fluid, q, vec4(depth, depth_b[p].y, packed, 1.0));
    imageStore(normals, q, vec4(n, 1.0));
}
