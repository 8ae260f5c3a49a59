// An invocation's ray counts added to its workgroup's slot of `counters` (camera, shadow and
// secondary rays, pixels near lavapipe's loop limit, most loop iterations per sample): one
// atomic per counter and invocation, for adapters without subgroup operations. The kernel holds
// this file or counters_subgroup.wgsl (src/gpu/kernel.rs); the CPU counts in RayCounts.

fn add_counts(slot: u32, traced: u32) {
    add_carried(slot + COUNTER_CAMERA, slot + COUNTER_CAMERA_CARRY, traced);
    add_carried(slot + COUNTER_SHADOW, slot + COUNTER_SHADOW_CARRY, shadow_rays);
    add_carried(slot + COUNTER_SECONDARY, slot + COUNTER_SECONDARY_CARRY, secondary_rays);
    if COUNT_LOOPS {
        if loop_iterations >= LOOP_GUARD {
            atomicAdd(&counters[slot + COUNTER_NEAR_LOOP_LIMIT], 1u);
        }
        atomicMax(&counters[slot + COUNTER_MOST_ITERATIONS], loop_iterations / max(traced, 1u));
    }
}

// What lavapipe's loop limit has counted for this invocation's SIMD group, as far as the kernel
// can tell: here the invocation's own count.
fn group_iterations(n: u32) -> u32 {
    return n;
}
