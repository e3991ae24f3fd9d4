#version 450
#extension GL_GOOGLE_include_directive : require
// Gameplay field (sph_core::field): each particle counted with its velocity in its cell, and
// shared between the cells whose centres surround it (multilinear weights, folded into the edge
// cells at the walls), in i32 fixed point so that integer atomics sum exactly in any order. Runs
// once per frame that something asks the water, after the steps; the library reads the sums back
// asynchronously.
#include "../common.glsl"

layout(set = 0, binding = BINDING_FIELD, std430) buffer FieldBuffer { int field[]; };
layout(push_constant, std430) uniform FieldPushBlock { FieldPush field_cells; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= stored_count()) {
        return;
    }
    VEC x = LOAD(positions[i]);
    // A free slot (removed since the last step) holds no water.
    if (isnan(x.x)) {
        return;
    }
    VEC v = LOAD(velocities[i]);
    // Clamped into the grid as the CPU bins (a NaN coordinate to the first cell).
    uint cell = 0u;
    for (int axis = DIM - 1; axis >= 0; --axis) {
        float u = floor((x[axis] - field_cells.origin[axis]) / field_cells.cell_size[axis]);
        float last = float(field_cells.dims[axis] - 1u);
        uint c = u >= 0.0 ? uint(min(u, last)) : 0u;
        cell = cell * field_cells.dims[axis] + c;
    }
    uint base = cell * FIELD_CELL_WORDS;
    atomicAdd(field[base], 1);
    for (int axis = 0; axis < DIM; ++axis) {
        atomicAdd(field[base + 1u + uint(axis)], int(round(v[axis] / field_cells.velocity_quantum)));
    }
    // The shares: per axis the lower surrounding cell centre and the weight of the upper one.
    ivec3 lower = ivec3(0);
    vec3 t = vec3(0.0);
    for (int axis = 0; axis < DIM; ++axis) {
        float u = (x[axis] - field_cells.origin[axis]) / field_cells.cell_size[axis] - 0.5;
        u = u >= -1.0 ? min(u, float(field_cells.dims[axis])) : -1.0;
        float lo = floor(u);
        lower[axis] = int(lo);
        t[axis] = u - lo;
    }
    for (uint corner = 0u; corner < (1u << uint(DIM)); ++corner) {
        uint index = 0u;
        float w = 1.0;
        for (int axis = DIM - 1; axis >= 0; --axis) {
            bool upper = ((corner >> uint(axis)) & 1u) == 1u;
            int c = clamp(lower[axis] + (upper ? 1 : 0), 0, int(field_cells.dims[axis]) - 1);
            w *= upper ? t[axis] : 1.0 - t[axis];
            index = index * field_cells.dims[axis] + uint(c);
        }
        atomicAdd(field[index * FIELD_CELL_WORDS + 4u], int(round(w / FIELD_SHARE_QUANTUM)));
    }
}
