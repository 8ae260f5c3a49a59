// Test entry points: single kernel functions, so that tests compare their bits with the CPU port's.

// Sample offsets for pixel i / samples, sample i % samples, for `sample_end` invocations (the
// adaptive sampler's n-th sample in its stratum, as the kernel places it).
@compute @workgroup_size(PROBE_GROUP, 1, 1)
fn probe_samples(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.sample_end {
        return;
    }
    let pixel = id.x / params.samples;
    var s = id.x % params.samples;
    if SAMPLER == SAMPLER_ADAPTIVE {
        s = adaptive_stratum(pixel, s);
    }
    let o = sample_offset(pixel, s);
    accum[id.x] = vec4<f32>(o, 0.0, 0.0);
}

// offset_from_terms of the point geometry[3i] along the normal geometry[3i + 1], of the terms
// geometry[3i + 2] (zero: offset_ray_origin's offset).
@compute @workgroup_size(PROBE_GROUP, 1, 1)
fn probe_offsets(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.sample_end {
        return;
    }
    let k = 3u * id.x;
    let p = geometry[k].xyz;
    let n = geometry[k + 1u].xyz;
    accum[id.x] = vec4<f32>(offset_from_terms(p, n, geometry[k + 2u].xyz, offset_ray_origin(p, n)), 0.0);
}

// closest_hit of the ray from accum[2i] along accum[2i + 1], written to accum[2i]: (t, 1) on a
// hit, (t_max, 0) on a miss.
@compute @workgroup_size(PROBE_GROUP, 1, 1)
fn probe_hits(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.sample_end {
        return;
    }
    let hit = closest_hit(Ray(accum[2u * id.x].xyz, accum[2u * id.x + 1u].xyz), T_MAX);
    accum[2u * id.x] = vec4<f32>(hit.t, select(0.0, 1.0, hit.hit), 0.0, 0.0);
}

// add_carried by one workgroup at once: counters[0] starts at accum[0]'s value (its low and high
// 16 bits in x and y, exact in f32), then invocation i < sample_end adds accum[1 + i].x. The
// word's low and high 16 bits and the carry come back in accum[0].
@compute @workgroup_size(PROBE_GROUP, 1, 1)
fn probe_carry(@builtin(local_invocation_index) i: u32) {
    if i == 0u {
        atomicStore(&counters[0], u32(accum[0].x) | (u32(accum[0].y) << 16u));
        atomicStore(&counters[1], 0u);
    }
    storageBarrier();
    workgroupBarrier();
    if i < params.sample_end {
        add_carried(0u, 1u, u32(accum[1u + i].x));
    }
    storageBarrier();
    workgroupBarrier();
    if i == 0u {
        let word = atomicLoad(&counters[0]);
        let carry = atomicLoad(&counters[1]);
        accum[0] = vec4<f32>(f32(word & 0xffffu), f32(word >> 16u), f32(carry), 0.0);
    }
}
