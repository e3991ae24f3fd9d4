#version 450
#extension GL_GOOGLE_include_directive : require
// Position-based step 3b (after each constraint pass, with a max_density_error): one workgroup
// sums the constraint pass's per-workgroup compressions and decides on the device, without a
// readback, whether the step has converged: mean C within max_density_error. Then this step's
// later passes skip their work (72 returns, 74 only keeps the iterate inside). It counts the
// corrections that run, and the frame's most per step goes to the statistics. The first
// iteration's (FIRST_ITERATION) starts the step's count.
#include "../common.glsl"
#include "../reduce.glsl"
#ifndef FIRST_ITERATION
#define FIRST_ITERATION 0
#endif

void main() {
#if !FIRST_ITERATION
    if (convergence.converged != 0u) {
        return;
    }
#endif
    uint blocks = (params.particle_count + WORKGROUP_SIZE - 1u) / WORKGROUP_SIZE;
    float sum = 0.0;
    for (uint b = gl_LocalInvocationID.x; b < blocks; b += WORKGROUP_SIZE) {
        sum += error_partials[b];
    }
    float total = workgroup_sum(sum);
    if (gl_LocalInvocationID.x == 0u) {
        bool done = total <= params.max_density_error * float(params.particle_count);
#if FIRST_ITERATION
        uint ran = 0u;
#else
        uint ran = convergence.iterations;
#endif
        ran += done ? 0u : 1u;
        convergence.converged = done ? 1u : 0u;
        convergence.iterations = ran;
        atomicMax(stats.max_iterations, ran);
    }
}
