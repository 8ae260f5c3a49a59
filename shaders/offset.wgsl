// Secondary-ray origins that cannot re-hit their own surface (Wächter & Binder, Ray Tracing Gems
// ch. 6): ported to the CPU as src/cpu/offset.rs, whose f32 version gives the same bits.

// OFFSET_ORIGIN, OFFSET_FLOAT_SCALE and OFFSET_INT_SCALE: the published constants, generated into
// the prelude from src/cpu/offset.rs, as is OFFSET_MIN_ULPS.

fn offset_ray_origin(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let of_i = step_ulps(vec3<i32>(OFFSET_INT_SCALE * n), n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    return select(p_i, p + OFFSET_FLOAT_SCALE * n, abs(p) < vec3<f32>(OFFSET_ORIGIN));
}

// `ulps`, at least OFFSET_MIN_ULPS to the side of each component of `n` that is not 0: truncated,
// a component below 1/256 moved its coordinate by none (src/cpu/offset.rs). A subnormal one counts
// as 0, as a device that flushes it sees it. (The prelude's constants are u32 or f32: hence i32().)
fn step_ulps(ulps: vec3<i32>, n: vec3<f32>) -> vec3<i32> {
    let least = vec3<i32>(i32(OFFSET_MIN_ULPS));
    let short = (abs(ulps) < least) & (abs(n) >= vec3<f32>(F32_MIN_NORMAL));
    return select(ulps, select(-least, least, n > vec3<f32>(0.0)), short);
}

// `p` offset as `plain` (offset_ray_origin(p, n), which the caller has), but each coordinate off
// the absolute step's region whose `terms` (the magnitudes it was summed from) exceed it
// OFFSET_TERMS_RATIO-fold steps by their ULPs: it rounds by them, not by its own (src/cpu/offset.rs).
fn offset_from_terms(p: vec3<f32>, n: vec3<f32>, terms: vec3<f32>, plain: vec3<f32>) -> vec3<f32> {
    let ulp = bitcast<vec3<f32>>(bitcast<vec3<u32>>(terms) & vec3<u32>(0x7f800000u)) * F32_EPSILON;
    let by_terms = p + vec3<f32>(step_ulps(vec3<i32>(OFFSET_INT_SCALE * n), n)) * ulp;
    let wide = (terms > OFFSET_TERMS_RATIO * abs(p)) & (abs(p) >= vec3<f32>(OFFSET_ORIGIN));
    return select(plain, by_terms, wide);
}

fn offset_in_frame(p: vec3<f32>, n: vec3<f32>, anchor: vec3<f32>, scale: f32) -> vec3<f32> {
    return anchor + scale * offset_ray_origin((p - anchor) / scale, n);
}

// The same power as src/geometry.rs's, which reads it off the f64's bits; by bits here it was
// no faster on lavapipe (docs/BENCHMARKS.md, "The nearest power of two by its bits").
fn power_of_two_near(x: f32) -> f32 {
    // max() keeps log2 finite: WGSL assumes finite math.
    return select(1.0, exp2(round(log2(max(x, 1e-30)))), x > 0.0);
}
