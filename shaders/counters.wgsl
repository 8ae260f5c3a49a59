// An invocation's ray counts added to its workgroup's slot of `counters` (camera, shadow and
// secondary rays, pixels near lavapipe's loop limit, most loop iterations per sample): one
// atomic per counter and invocation, for adapters without subgroup operations. The kernel holds
// this file or counters_subgroup.wgsl (src/gpu/kernel.rs); the CPU counts in RayCounts.

fn add_counts(slot: u32, traced: u32) {
    atomicAdd(&counters[slot], traced);
    atomicAdd(&counters[slot + 1u], shadow_rays);
    atomicAdd(&counters[slot + 2u], secondary_rays);
    if loop_iterations >= LOOP_GUARD {
        atomicAdd(&counters[slot + 3u], 1u);
    }
    atomicMax(&counters[slot + 4u], loop_iterations / max(traced, 1u));
}

// What lavapipe's loop limit has counted for this invocation's SIMD group, as far as the kernel
// can tell: here the invocation's own count.
fn group_iterations(n: u32) -> u32 {
    return n;
}
