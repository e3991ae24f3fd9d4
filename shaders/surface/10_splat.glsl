#version 450
#extension GL_GOOGLE_include_directive : require
// Surface pass 1, one thread per particle: the particle as a sphere, ray-traced over the pixels
// its disc covers, into the nearest-front depth, the thickness and the colour and foam sums (a
// spray particle's foam is its whiteness).
#include "common_3d.glsl"

layout(set = 0, binding = SURFACE_BINDING_INSTANCES, std430) readonly buffer Instances { float instances[]; };

// A sphere covers at most this many pixels across: nearer than that, its disc is cut (a sphere
// filling the screen is not what SURFACE is for, and the cost is the square of this).
const float MAX_PIXELS = 64.0;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    uint b = i * INSTANCE_FLOATS;
    // A free slot of the budget is an instance of scale 0: no fluid.
    if (instances[b] == 0.0) {
        return;
    }
    vec3 local = vec3(instances[b + 3u], instances[b + 7u], instances[b + 11u]);
    vec3 colour = vec3(instances[b + 12u], instances[b + 13u], instances[b + 14u]);
    // The speed (the custom data's first float): none at foam_speed, full foam at twice it.
    uint custom = b + INSTANCE_FLOATS - INSTANCE_CUSTOM_FLOATS;
    float foam = params.foam_speed > 0.0 ? clamp(instances[custom] / params.foam_speed - 1.0, 0.0, 1.0) : 0.0;
    // Spray, a particle that has left the water: white like foam, from its density's share of the
    // rest density (the second float; 0 is not measured yet) under spray_density, fully under
    // half of it.
    float density = instances[custom + 1u];
    if (params.spray_density > 0.0 && density > 0.0) {
        foam = max(foam, clamp(2.0 - 2.0 * density / params.spray_density, 0.0, 1.0));
    }
    vec3 centre = (params.local_to_view * vec4(local, 1.0)).xyz;
    float r = params.radius;
    if (-centre.z <= r) {
        return;
    }
    // The disc's box on screen: the projected centre, and a radius from the projection's scale.
    vec4 clip = params.projection * vec4(centre, 1.0);
    vec2 ndc = clip.xy / clip.w;
    vec2 pixel = vec2((ndc.x + 1.0) * 0.5 * params.size.x, (1.0 - ndc.y) * 0.5 * params.size.y);
    float scale = params.projection[1][1] * 0.5 * params.size.y;
    float reach = min(r * scale / (params.projection[3][3] == 0.0 ? -centre.z - r : 1.0), MAX_PIXELS * 0.5);
    ivec2 lo = max(ivec2(floor(pixel - reach)), ivec2(0));
    ivec2 hi = min(ivec2(ceil(pixel + reach)), ivec2(params.size) - 1);
    for (int y = lo.y; y <= hi.y; ++y) {
        for (int x = lo.x; x <= hi.x; ++x) {
            vec3 origin, direction;
            pixel_ray(vec2(x, y) + 0.5, origin, direction);
            vec3 oc = centre - origin;
            float along = dot(oc, direction);
            float miss2 = dot(oc, oc) - along * along;
            if (miss2 >= r * r) {
                continue;
            }
            float half_chord = sqrt(r * r - miss2);
            float front = -(origin + direction * (along - half_chord)).z;
            uint p = uint(y) * uint(params.size.x) + uint(x);
            atomicMax(depth_bits[p], ~floatBitsToUint(front));
            uint chord = uint(2.0 * half_chord / r * CHORD_UNITS);
            atomicAdd(thickness[p], chord);
            for (uint c = 0u; c < 3u; ++c) {
                atomicAdd(colour_sums[p * COLOUR_SUMS + c], uint(colour[c] * float(chord)));
            }
            if (foam > 0.0) {
                atomicAdd(colour_sums[p * COLOUR_SUMS + 3u], uint(foam * float(chord)));
            }
        }
    }
}
