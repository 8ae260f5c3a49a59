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

// offset_ray_origin of the point geometry[2i] along the normal geometry[2i + 1].
@compute @workgroup_size(PROBE_GROUP, 1, 1)
fn probe_offsets(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.sample_end {
        return;
    }
    accum[id.x] = vec4<f32>(offset_ray_origin(geometry[2u * id.x].xyz, geometry[2u * id.x + 1u].xyz), 0.0);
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
