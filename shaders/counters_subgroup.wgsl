// add_counts of counters.wgsl with each counter summed over the subgroup first, so that one
// invocation per subgroup does the atomics: on lavapipe (subgroups of 8) a render is 3 % faster.

fn add_counts(slot: u32, traced: u32) {
    let camera = subgroupAdd(traced);
    let shadow = subgroupAdd(shadow_rays);
    let secondary = subgroupAdd(secondary_rays);
    var near_limit = 0u;
    var most = 0u;
    if COUNT_LOOPS {
        near_limit = subgroupAdd(u32(loop_iterations >= LOOP_GUARD));
        most = subgroupMax(loop_iterations / max(traced, 1u));
    }
    // The first active invocation: pixels outside the tile have returned.
    if subgroupExclusiveAdd(1u) == 0u {
        add_carried(slot + COUNTER_CAMERA, slot + COUNTER_CAMERA_CARRY, camera);
        add_carried(slot + COUNTER_SHADOW, slot + COUNTER_SHADOW_CARRY, shadow);
        add_carried(slot + COUNTER_SECONDARY, slot + COUNTER_SECONDARY_CARRY, secondary);
        if COUNT_LOOPS {
            atomicAdd(&counters[slot + COUNTER_NEAR_LOOP_LIMIT], near_limit);
            atomicMax(&counters[slot + COUNTER_MOST_ITERATIONS], most);
        }
    }
}

// group_iterations of counters.wgsl: the most any active invocation of the subgroup counted.
fn group_iterations(n: u32) -> u32 {
    return subgroupMax(n);
}
