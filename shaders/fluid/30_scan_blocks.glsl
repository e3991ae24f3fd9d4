#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2a: exclusive prefix sum of the counts within each block of SCAN_BLOCK keys (the start of
// each key's run, relative to its block: run_start adds the block's offset), and each block's
// total.
#include "../common.glsl"
#include "../scan.glsl"

void main() {
    uint keys = params.scanned_keys;
    uint first = gl_WorkGroupID.x * SCAN_BLOCK + gl_LocalInvocationID.x * SCAN_ITEMS_PER_THREAD;
    uint sum = 0u;
    for (uint k = first; k < min(first + SCAN_ITEMS_PER_THREAD, keys); ++k) {
        sum += cell_count[k];
    }
    uint block_total;
    uint running = workgroup_exclusive_scan(sum, block_total);
    for (uint k = first; k < min(first + SCAN_ITEMS_PER_THREAD, keys); ++k) {
        cell_start[k] = running;
        running += cell_count[k];
    }
    if (gl_LocalInvocationID.x == 0u) {
        block_totals[gl_WorkGroupID.x] = block_total;
    }
}
