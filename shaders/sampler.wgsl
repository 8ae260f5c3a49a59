// Pixel sample positions from a counter-based hash: ported to the CPU as src/cpu/sampler.rs.

// SAMPLER (prepended by the host) picks one of SAMPLER_UNIFORM, SAMPLER_STRATIFIED,
// SAMPLER_GRID and SAMPLER_ADAPTIVE (src/gpu/interface.rs) at compile time.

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
    // The adaptive sampler picks which strata to trace; each is placed as stratified.
    if SAMPLER == SAMPLER_STRATIFIED || SAMPLER == SAMPLER_ADAPTIVE {
        let jitter = vec2<f32>(unit_f32(random_u32(pixel, sample, seed, 0u)), unit_f32(random_u32(pixel, sample, seed, 1u)));
        return vec2<f32>((f32(i) + jitter.x) / f32(k), (f32(j) + jitter.y) / f32(k));
    }
    return vec2<f32>((f32(i) + 0.5) / f32(k), (f32(j) + 0.5) / f32(k));
}

// The adaptive sampler's base stratum in quadrant q of the k×k pattern (k even), picked by hash.
fn base_sample(pixel: u32, seed: u32, k: u32, q: u32) -> u32 {
    let half = k / 2u;
    let r = random_u32(pixel, q, seed, 2u);
    let i = r % half;
    let j = (r / half) % half;
    return ((q / 2u) * half + j) * k + (q % 2u) * half + i;
}

// The stratum of the adaptive sampler's n-th sample of a pixel: the four base strata first, then
// the others in ascending order.
fn adaptive_stratum(pixel: u32, n: u32) -> u32 {
    let k = params.grid_side;
    let seed = params.seed;
    if n < 4u {
        return base_sample(pixel, seed, k, n);
    }
    var b = array<u32, 4>(base_sample(pixel, seed, k, 0u), base_sample(pixel, seed, k, 1u), base_sample(pixel, seed, k, 2u), base_sample(pixel, seed, k, 3u));
    // Sorted, so that each base stratum at or below the running index pushes it one further.
    for (var i = 1u; i < 4u; i++) {
        for (var j = i; j > 0u && b[j - 1u] > b[j]; j--) {
            let t = b[j];
            b[j] = b[j - 1u];
            b[j - 1u] = t;
        }
    }
    var s = n - 4u;
    for (var q = 0u; q < 4u; q++) {
        if b[q] <= s {
            s += 1u;
        }
    }
    return s;
}
