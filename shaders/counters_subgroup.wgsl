// add_counts of counters.wgsl with each counter summed over the subgroup first, so that one
// invocation per subgroup does the atomics: on lavapipe (subgroups of 8) a render is 3 % faster.

fn add_counts(slot: u32, traced: u32) {
    let camera = subgroupAdd(traced);
    let shadow = subgroupAdd(shadow_rays);
    let secondary = subgroupAdd(secondary_rays);
    let near_limit = subgroupAdd(u32(loop_iterations >= LOOP_GUARD));
    let most = subgroupMax(loop_iterations / max(traced, 1u));
    // The first active invocation: pixels outside the tile have returned.
    if subgroupExclusiveAdd(1u) == 0u {
        atomicAdd(&counters[slot], camera);
        atomicAdd(&counters[slot + 1u], shadow);
        atomicAdd(&counters[slot + 2u], secondary);
        atomicAdd(&counters[slot + 3u], near_limit);
        atomicMax(&counters[slot + 4u], most);
    }
}

// group_iterations of counters.wgsl: the most any active invocation of the subgroup counted.
fn group_iterations(n: u32) -> u32 {
    return subgroupMax(n);
}
