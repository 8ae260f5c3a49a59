// Pixel sample positions from a counter-based hash: ported to the CPU as src/cpu/sampler.rs.

// SAMPLER (prepended by the host) picks one of SAMPLER_UNIFORM, SAMPLER_STRATIFIED and
// SAMPLER_GRID (src/gpu/interface.rs) at compile time.

// Chris Wellons' lowbias32.
fn hash_u32(v: u32) -> u32 {
    var x = v;
    x ^= x >> 16u;
    x *= 0x7feb352du;
    x ^= x >> 15u;
    x *= 0x846ca68bu;
    x ^= x >> 16u;
    return x;
}

fn random_u32(pixel: u32, sample: u32, seed: u32, dim: u32) -> u32 {
    return hash_u32(hash_u32(hash_u32(hash_u32(seed) ^ pixel) ^ sample) ^ dim);
}

fn unit_f32(h: u32) -> f32 {
    return f32(h >> 8u) * (1.0 / 16777216.0);
}

fn sample_offset(pixel: u32, sample: u32) -> vec2<f32> {
    let k = params.grid_side;
    let seed = params.seed;
    if SAMPLER == SAMPLER_UNIFORM {
        return vec2<f32>(unit_f32(random_u32(pixel, sample, seed, 0u)), unit_f32(random_u32(pixel, sample, seed, 1u)));
    }
    let i = sample % k;
    let j = sample / k;
    if SAMPLER == SAMPLER_STRATIFIED {
        let jitter = vec2<f32>(unit_f32(random_u32(pixel, sample, seed, 0u)), unit_f32(random_u32(pixel, sample, seed, 1u)));
        return vec2<f32>((f32(i) + jitter.x) / f32(k), (f32(j) + jitter.y) / f32(k));
    }
    return vec2<f32>((f32(i) + 0.5) / f32(k), (f32(j) + 0.5) / f32(k));
}
