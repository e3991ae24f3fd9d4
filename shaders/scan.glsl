// The workgroup prefix sum that both levels of the hash table's scan use
// (fluid/30_scan_blocks.glsl, fluid/32_scan_totals.glsl).
#ifndef SPH_SCAN
#define SPH_SCAN

shared uint scan_values[WORKGROUP_SIZE];

// Exclusive prefix sum of `value` over the workgroup's threads (Hillis-Steele); `total` gets the
// sum over all threads. Every thread of the workgroup must call it (it holds barriers).
uint workgroup_exclusive_scan(uint value, out uint total) {
    uint t = gl_LocalInvocationID.x;
    scan_values[t] = value;
    barrier();
    for (uint offset = 1u; offset < WORKGROUP_SIZE; offset <<= 1u) {
        uint before = t >= offset ? scan_values[t - offset] : 0u;
        barrier();
        scan_values[t] += before;
        barrier();
    }
    total = scan_values[WORKGROUP_SIZE - 1u];
    uint inclusive = scan_values[t];
    // The next call overwrites the shared values.
    barrier();
    return inclusive - value;
}

#endif
