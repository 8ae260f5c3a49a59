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

// The side after m of the adaptive sampler's levels on a k×k grid (k even): 1, then each double
// that still divides k, then k.
fn next_side(m: u32, k: u32) -> u32 {
    if k % (2u * m) == 0u {
        return 2u * m;
    }
    return k;
}

// A cell picked by hash in block `block` of level `level`, whose blocks are b×b cells.
fn hashed_cell(pixel: u32, seed: u32, level: u32, side: u32, b: u32, block: vec2<u32>) -> vec2<u32> {
    let r = random_u32(pixel, block.y * side + block.x, seed, 1u + level);
    return vec2<u32>(block.x * b + r % b, block.y * b + (r / b) % b);
}

// The cell traced in block `block` of the level of side `side`: the previous level's cell where
// it lies in this block, else one by hash.
fn chosen_cell(pixel: u32, seed: u32, k: u32, side: u32, block: vec2<u32>) -> vec2<u32> {
    var m = 1u;
    var l = 1u;
    var cell = hashed_cell(pixel, seed, 1u, 1u, k, vec2<u32>(0u));
    while m < side {
        m = next_side(m, k);
        l += 1u;
        let b = k / m;
        let ancestor = block / (side / m);
        if any(cell / b != ancestor) {
            cell = hashed_cell(pixel, seed, l, m, b, ancestor);
        }
    }
    return cell;
}

// The stratum of the adaptive sampler's n-th sample of a pixel: level by level, one stratum of
// the whole grid first, then at each level the new blocks' strata, parent block by parent block.
fn adaptive_stratum(pixel: u32, n: u32) -> u32 {
    let k = params.grid_side;
    let seed = params.seed;
    if n == 0u {
        let c = chosen_cell(pixel, seed, k, 1u, vec2<u32>(0u));
        return c.y * k + c.x;
    }
    var prev = 1u;
    var level = 1u;
    loop {
        let side = next_side(prev, k);
        level += 1u;
        if n < side * side {
            let r = side / prev;
            let t = n - prev * prev;
            let p = t / (r * r - 1u);
            var child = t % (r * r - 1u);
            let parent = vec2<u32>(p % prev, p / prev);
            // The child block that holds the parent's cell is skipped: it has its stratum.
            let b = k / side;
            let c = chosen_cell(pixel, seed, k, prev, parent);
            let own = (c.y / b - parent.y * r) * r + (c.x / b - parent.x * r);
            if child >= own {
                child += 1u;
            }
            let cell = hashed_cell(pixel, seed, level, side, b, parent * r + vec2<u32>(child % r, child / r));
            return cell.y * k + cell.x;
        }
        prev = side;
    }
    return 0u;
}
