// The colour of a texture at a surface point: ported to the CPU as src/cpu/texture.rs. The
// arithmetic is the contract in docs/scene-format.md, step by step, in the same order.

fn texture_value(index: u32, local: vec3<f32>, uv: vec2<f32>) -> vec3<f32> {
    let t = textures[index];
    let q = transform_point(t.to_texture, local);
    if !HAS_IMAGE_TEXTURES || t.kind == TEXTURE_CHECKER {
        return select(t.color0, t.color1, checker_index(q) == 1u);
    }
    var st = vec2<f32>(q.x, q.y);
    if t.mapping == MAPPING_SPHERICAL {
        st = spherical_uv(q);
    } else if t.mapping == MAPPING_UV {
        st = uv;
    }
    return image_value(t, st);
}

fn checker_index(q: vec3<f32>) -> u32 {
    let s = floor(q.x + CHECKER_NUDGE) + floor(q.y + CHECKER_NUDGE) + floor(q.z + CHECKER_NUDGE);
    return u32(s - 2.0 * floor(s * 0.5)) & 1u;
}

fn spherical_uv(q: vec3<f32>) -> vec2<f32> {
    let len = length(q);
    var d = vec3<f32>(0.0, 0.0, 1.0);
    if len > 0.0 {
        d = q / len;
    }
    return vec2<f32>(0.5 + atan2(d.x, d.z) / 6.283185307179586, 0.5 + asin(clamp(d.y, -1.0, 1.0)) / 3.141592653589793);
}

fn wrap_coordinate(x: f32, clamp_to_edge: bool) -> f32 {
    if clamp_to_edge {
        return clamp(x, 0.0, 1.0);
    }
    return x - floor(x);
}

fn wrap_index(i: f32, n: u32, clamp_to_edge: bool) -> u32 {
    let last = f32(n) - 1.0;
    var j = clamp(i, 0.0, last);
    if !clamp_to_edge && i < 0.0 {
        j = last;
    } else if !clamp_to_edge && i > last {
        j = 0.0;
    }
    return u32(j);
}

fn image_value(t: Texture, uv: vec2<f32>) -> vec3<f32> {
    let clamp_to_edge = (t.sampling & SAMPLING_CLAMP) != 0u;
    let w = f32(t.width);
    let h = f32(t.height);
    let u = wrap_coordinate(uv.x, clamp_to_edge);
    let v = wrap_coordinate(uv.y, clamp_to_edge);
    if (t.sampling & SAMPLING_BILINEAR) == 0u {
        let x = max(min(floor(u * w), w - 1.0), 0.0);
        let y = max(min(floor((1.0 - v) * h), h - 1.0), 0.0);
        return texel(t, u32(x), u32(y));
    }
    let x = u * w - 0.5;
    let y = (1.0 - v) * h - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let i0 = wrap_index(x0, t.width, clamp_to_edge);
    let i1 = wrap_index(x0 + 1.0, t.width, clamp_to_edge);
    let j0 = wrap_index(y0, t.height, clamp_to_edge);
    let j1 = wrap_index(y0 + 1.0, t.height, clamp_to_edge);
    return (1.0 - fx) * (1.0 - fy) * texel(t, i0, j0) + fx * (1.0 - fy) * texel(t, i1, j0) + (1.0 - fx) * fy * texel(t, i0, j1) + fx * fy * texel(t, i1, j1);
}

fn texel(t: Texture, x: u32, y: u32) -> vec3<f32> {
    return texel_at(t.first_texel + y * t.width + x).xyz;
}
