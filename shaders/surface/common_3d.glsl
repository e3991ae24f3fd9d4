// What the screen-space surface passes (FluidSimulation3D.render_mode = SURFACE) share: the
// frame's parameters and the per-pixel buffers, one thread per pixel in rows from the image's
// top, at the fluid's resolution (the viewport's times surface_resolution_scale).

// The instances are the 3D fluid's, whatever DIM a validator is given.
#undef DIM
#define DIM 3
#include "../generated/layout.glsl"

layout(local_size_x = WORKGROUP_SIZE) in;

// SurfaceParams: the frame's matrices, size, filter and foam speed.
layout(set = 0, binding = SURFACE_BINDING_PARAMS, std430) readonly buffer SurfaceParamsBuffer { SurfaceParams params; };

// Per pixel: the nearest sphere's front as ~floatBitsToUint(view depth) (0: no fluid; atomicMax
// keeps the nearest), the summed chord lengths in 1/128 radius, and the speed colours (RGB) and
// the foam (0 to 1), weighted by chord.
layout(set = 0, binding = SURFACE_BINDING_DEPTH_BITS, std430) buffer DepthBits { uint depth_bits[]; };
layout(set = 0, binding = SURFACE_BINDING_THICKNESS, std430) buffer Thickness { uint thickness[]; };
layout(set = 0, binding = SURFACE_BINDING_COLOUR_SUMS, std430) buffer ColourSums { uint colour_sums[]; };
// The filter's two buffers: view depth (0 where there is no fluid) and thickness (view units).
layout(set = 0, binding = SURFACE_BINDING_DEPTH_A, std430) buffer DepthA { vec2 depth_a[]; };
layout(set = 0, binding = SURFACE_BINDING_DEPTH_B, std430) buffer DepthB { vec2 depth_b[]; };

const float CHORD_UNITS = 128.0;
const uint COLOUR_SUMS = 4u;

// The view-space ray through a pixel centre (origin, direction), for a perspective or an
// orthographic projection; rows counted from the image's top.
void pixel_ray(vec2 pixel, out vec3 origin, out vec3 direction) {
    vec2 ndc = vec2(pixel.x / params.size.x * 2.0 - 1.0, 1.0 - pixel.y / params.size.y * 2.0);
    vec4 p = params.inverse_projection * vec4(ndc, 0.5, 1.0);
    vec3 on_ray = p.xyz / p.w;
    if (params.projection[3][3] == 0.0) {
        origin = vec3(0.0);
        direction = normalize(on_ray);
    } else {
        origin = vec3(on_ray.xy, 0.0);
        direction = vec3(0.0, 0.0, -1.0);
    }
}

// The pixel of a per-pixel thread, or (-1, -1) past the last.
ivec2 thread_pixel() {
    uint width = uint(params.size.x);
    uint i = gl_GlobalInvocationID.x;
    if (i >= width * uint(params.size.y)) {
        return ivec2(-1);
    }
    return ivec2(i % width, i / width);
}
