#version 450
#extension GL_GOOGLE_include_directive : require
// Surface pass 4, one thread per pixel: the smoothed depth, the thickness (view units) and the
// mean speed colour (packed RGBA8 in a float's bits) into the texture the node's composite
// material reads; (0, 0, 0, 0) where there is no fluid.
#include "common_3d.glsl"

layout(set = 0, binding = SURFACE_BINDING_IMAGE, rgba32f) writeonly uniform image2D fluid;

void main() {
    ivec2 q = thread_pixel();
    if (q.x < 0) {
        return;
    }
    uint p = uint(q.y) * uint(params.size.x) + uint(q.x);
    float depth = depth_b[p];
    if (depth <= 0.0) {
        imageStore(fluid, q, vec4(0.0));
        return;
    }
    float chord = float(thickness[p]);
    vec3 colour = vec3(colour_sums[p * 3u], colour_sums[p * 3u + 1u], colour_sums[p * 3u + 2u]) / max(chord, 1.0);
    // The top byte (the "alpha", 0x40) keeps the float's exponent normal: never a NaN or a
    // denormal that a device could flush or canonicalise.
    float packed = uintBitsToFloat(packUnorm4x8(vec4(colour, 0.25)));
    imageStore(fluid, q, vec4(depth, chord / CHORD_UNITS * params.radius, packed, 1.0));
}
