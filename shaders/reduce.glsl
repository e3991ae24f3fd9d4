// The workgroup sum that the position-based step's stop uses (fluid/72_pbf_constraint.glsl,
// fluid/76_pbf_converged.glsl).
#ifndef SPH_REDUCE
#define SPH_REDUCE

shared float reduce_values[WORKGROUP_SIZE];

// The sum of `value` over the workgroup's threads (a tree over shared memory), for every
// thread. Every thread of the workgroup must call it (it holds barriers).
float workgroup_sum(float value) {
    uint t = gl_LocalInvocationID.x;
    reduce_values[t] = value;
    barrier();
    for (uint half_size = WORKGROUP_SIZE / 2u; half_size > 0u; half_size >>= 1u) {
        if (t < half_size) {
            reduce_values[t] += reduce_values[t + half_size];
        }
        barrier();
    }
    float total = reduce_values[0];
    // The next call overwrites the shared values.
    barrier();
    return total;
}

#endif
