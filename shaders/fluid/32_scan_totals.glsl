#version 450
#extension GL_GOOGLE_include_directive : require
// Step 2b: one workgroup turns the block totals into block offsets (an exclusive prefix sum), a
// chunk of SCAN_BLOCK totals at a time.
#include "../common.glsl"
#include "../scan.glsl"

void main() {
    uint carry = 0u;
    for (uint chunk = 0u; chunk < params.scan_blocks; chunk += SCAN_BLOCK) {
        uint first = chunk + gl_LocalInvocationID.x * SCAN_ITEMS_PER_THREAD;
        uint last = min(first + SCAN_ITEMS_PER_THREAD, params.scan_blocks);
        uint sum = 0u;
        for (uint b = first; b < last; ++b) {
            sum += block_totals[b];
        }
        uint chunk_total;
        uint running = carry + workgroup_exclusive_scan(sum, chunk_total);
        for (uint b = first; b < last; ++b) {
            uint total = block_totals[b];
            block_totals[b] = running;
            running += total;
        }
        carry += chunk_total;
    }
}
