// Test entry points: single kernel functions, so that tests compare their bits with the CPU port's.

// Sample offsets for pixel i / samples, sample i % samples, for `sample_end` invocations.
@compute @workgroup_size(64, 1, 1)
fn probe_samples(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.sample_end {
        return;
    }
    let o = sample_offset(id.x / params.samples, id.x % params.samples);
    accum[id.x] = vec4<f32>(o, 0.0, 0.0);
}

// offset_ray_origin of the point geometry[2i] along the normal geometry[2i + 1].
@compute @workgroup_size(64, 1, 1)
fn probe_offsets(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.sample_end {
        return;
    }
    accum[id.x] = vec4<f32>(offset_ray_origin(geometry[2u * id.x].xyz, geometry[2u * id.x + 1u].xyz), 0.0);
}
