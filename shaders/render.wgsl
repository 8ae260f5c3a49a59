// One invocation per pixel of the tile, over the dispatch's range of samples: ported to the CPU as
// src/cpu/render.rs. The CPU renders rows; here BLOCK×BLOCK blocks (one workgroup each: large,
// since lavapipe pays a fixed cost per workgroup) are scattered over the dispatch so that each
// lavapipe thread, which takes a contiguous run of workgroups, gets a fair mix.

// The host's BLOCK and BLOCKS_PER_TILE (src/gpu/render.rs).
const BLOCK: u32 = 16u;
const BLOCKS_PER_TILE: u32 = 256u;

// Iterations past which a pixel may have been cut short by lavapipe's limit of 65535, with a
// margin for loops that the kernel does not count (those the compiler unrolls).
const LOOP_GUARD: u32 = 60000u;

// A prime above the most blocks a tile has (BLOCK_SCATTER_LIMIT), so the scatter is a permutation.
const BLOCK_SCATTER: u32 = 1031u;

@compute @workgroup_size(BLOCK, BLOCK, 1)
fn render(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_id) lid: vec3<u32>) {
    let block = (wg.x * BLOCK_SCATTER) % params.block_count;
    let local = lid.y * BLOCK + lid.x;
    let lane = local % 8u;
    let group = local / 8u;
    let x = params.tile_origin.x + (block % params.blocks_x) * BLOCK + 2u * (group % 8u) + lane % 2u;
    let y = params.tile_origin.y + (block / params.blocks_x) * BLOCK + 4u * (group / 8u) + lane / 2u;
    if x >= params.tile_origin.x + params.tile_size.x || y >= params.tile_origin.y + params.tile_size.y {
        return;
    }
    let index = y * params.width + x;
    var sum = vec3<f32>(0.0);
    shadow_rays = 0u;
    secondary_rays = 0u;
    loop_iterations = 0u;
    var traced = 0u;
    for (var s = params.sample_begin; s < params.sample_end; s++) {
        loop_iterations += 1u;
        sum += trace_ray(camera_ray(x, y, sample_offset(index, s)));
        traced += 1u;
    }
    // The accumulator holds one tile, so that no image is too large for a storage buffer.
    accum[(y - params.tile_origin.y) * params.tile_size.x + (x - params.tile_origin.x)] += vec4<f32>(sum, 0.0);
    let slot = (params.counter_slot * BLOCKS_PER_TILE + wg.x) * 5u;
    atomicAdd(&counters[slot], traced);
    atomicAdd(&counters[slot + 1u], shadow_rays);
    atomicAdd(&counters[slot + 2u], secondary_rays);
    if loop_iterations >= LOOP_GUARD {
        atomicAdd(&counters[slot + 3u], 1u);
    }
    atomicMax(&counters[slot + 4u], loop_iterations / max(traced, 1u));
}
