// The surface at a hit, rebuilt from the shape itself, with the origins of the rays that leave
// it: ported to the CPU as src/cpu/surface.rs.

struct Surface {
    point: vec3<f32>,
    geometric_normal: vec3<f32>,
    shading_normal: vec3<f32>,
    // The point in its object's space, where textures are looked up, and the mesh's
    // interpolated texture coordinates there (zero without them).
    local: vec3<f32>,
    uv: vec2<f32>,
    // Moved off the surface to the side the geometric normal points to, and to the other side.
    above: vec3<f32>,
    below: vec3<f32>,
}

fn surface_at(ray: Ray, hit: HitRecord) -> Surface {
    let i = hit.instance;
    let local = object_ray(i, ray);
    var p = local.origin + hit.t * local.dir;
    let kind = instances[i].kind;
    var ng: vec3<f32>;
    var ns: vec3<f32>;
    // The frame the point's error follows: (anchor, power-of-two size).
    var anchor = vec3<f32>(0.0);
    var size = 1.0;
    var uv = vec2<f32>(0.0);
    // The point is rebuilt from the surface itself: o + t·d errs relative to the ray origin.
    if HAS_MESHES && kind == KIND_MESH {
        let mesh = meshes[instances[i].mesh];
        let tri = triangle_at(mesh.first_triangle + hit.primitive);
        let v0 = geometry_at(tri.x).xyz;
        let v1 = geometry_at(tri.y).xyz;
        let v2 = geometry_at(tri.z).xyz;
        let b0 = 1.0 - hit.b1 - hit.b2;
        ng = cross(v1 - v0, v2 - v0);
        ns = ng;
        if SMOOTH_NORMALS && mesh.normal_offset != 0u {
            let off = mesh.normal_offset;
            ns = b0 * geometry_at(tri.x + off).xyz + hit.b1 * geometry_at(tri.y + off).xyz + hit.b2 * geometry_at(tri.z + off).xyz;
        }
        if HAS_IMAGE_TEXTURES && mesh.uv_offset != 0u {
            let off = mesh.uv_offset;
            uv = b0 * geometry_at(tri.x + off).xy + hit.b1 * geometry_at(tri.y + off).xy + hit.b2 * geometry_at(tri.z + off).xy;
        }
        p = b0 * v0 + hit.b1 * v1 + hit.b2 * v2;
        let root = mesh_root(i);
        let extent = root.max - root.min;
        size = power_of_two_near(max(extent.x, max(extent.y, extent.z)));
    } else {
        let g0 = instances[i].shape[0];
        let g1 = instances[i].shape[1];
        if HAS_SPHERES && kind == KIND_SPHERE {
            let r = p - g0.xyz;
            ng = r;
            ns = r;
            let len = length(r);
            if len > 0.0 {
                p = g0.xyz + r * (g0.w / len);
            }
            anchor = g0.xyz;
            size = power_of_two_near(g0.w);
        } else if HAS_BOXES && kind == KIND_BOX {
            let n = box_normal(p, g0.xyz, g1.xyz);
            let on_face = abs(n) > vec3<f32>(0.0);
            p = select(p, select(g0.xyz, g1.xyz, n > vec3<f32>(0.0)), on_face);
            ng = n;
            ns = n;
            let extent = g1.xyz - g0.xyz;
            size = power_of_two_near(max(extent.x, max(extent.y, extent.z)));
        } else if HAS_PLANES {
            p = p - dot(p - g0.xyz, g1.xyz) * g1.xyz;
            ng = g1.xyz;
            ns = g1.xyz;
            anchor = g0.xyz;
            size = plane_frame_size(i, p, p - g0.xyz, g1.xyz);
        }
    }
    let geometric_normal = safe_normalize(normal_to_world(i, ng));
    var shading_normal = safe_normalize(normal_to_world(i, ns));
    if all(shading_normal == vec3<f32>(0.0)) {
        shading_normal = geometric_normal;
    }
    // The world step, preceded by the shape frame's where that one is larger (as on the CPU).
    let to_world = instances[i].object_to_world;
    let point = transform_point(to_world, p);
    let n = safe_normalize(ng);
    let terms = transform_terms(to_world, p);
    let above = spawn_point(point, geometric_normal, transform_point(to_world, offset_in_frame(p, n, anchor, size)), terms);
    let below = spawn_point(point, -geometric_normal, transform_point(to_world, offset_in_frame(p, -n, anchor, size)), terms);
    return Surface(point, geometric_normal, shading_normal, p, uv, above, below);
}

// The size of the error frame of `on`, projected onto a plane at `d` from its point and placed by
// instance `i`: the projection's and the transform's rounding along the normal, not the distance
// (as on the CPU); where that is 0, no step of its own.
fn plane_frame_size(i: u32, on: vec3<f32>, d: vec3<f32>, n: vec3<f32>) -> f32 {
    let r = abs_products(instances[i].object_to_world, on);
    let w = abs(normal_to_world(i, n));
    let placed = w.x * r.x + w.y * r.y + w.z * r.z;
    let a = abs(d);
    let along = max(dot(a, abs(n)) + placed, max(a.x, max(a.y, a.z)) * PLANE_FRAME_FLOOR);
    return select(F32_MIN_NORMAL, power_of_two_near(along), along > 0.0);
}

// `point` offset along `n` in world space, from `shape` (the point offset in its shape's frame)
// when that moved it farther than the plain world step; `terms`, the magnitudes of the point's
// transform products, may lengthen either step (compared with the longer one, the shape's step
// could lose where it won before).
fn spawn_point(point: vec3<f32>, n: vec3<f32>, shape: vec3<f32>, terms: vec3<f32>) -> vec3<f32> {
    let world = offset_ray_origin(point, n);
    let ds = shape - point;
    let dw = world - point;
    if dot(ds, ds) > dot(dw, dw) {
        return offset_from_terms(shape, n, terms, offset_ray_origin(shape, n));
    }
    return offset_from_terms(point, n, terms, world);
}

// The magnitudes |M| |p| + |t| that m p + t sums per coordinate: where they exceed the result
// (a huge box's face seen near the camera, its origin far), it rounds by their ULPs.
fn transform_terms(m: array<vec4<f32>, 3>, p: vec3<f32>) -> vec3<f32> {
    return abs_products(m, p) + abs(vec3<f32>(m[0].w, m[1].w, m[2].w));
}

// |M| |p| for the rows of an affine map: the magnitudes of the products M p sums per coordinate.
fn abs_products(m: array<vec4<f32>, 3>, p: vec3<f32>) -> vec3<f32> {
    let a = abs(p);
    return vec3<f32>(dot(abs(m[0].xyz), a), dot(abs(m[1].xyz), a), dot(abs(m[2].xyz), a));
}

// Through the inverse transpose: the transpose of world_to_object's linear part.
fn normal_to_world(i: u32, n: vec3<f32>) -> vec3<f32> {
    let m = instances[i].world_to_object;
    return n.x * m[0].xyz + n.y * m[1].xyz + n.z * m[2].xyz;
}

// Zero stays zero (normalize would make NaN); tiny vectors are rescaled first so dot() cannot underflow.
fn safe_normalize(v: vec3<f32>) -> vec3<f32> {
    let m = max(abs(v.x), max(abs(v.y), abs(v.z)));
    if m == 0.0 {
        return vec3<f32>(0.0);
    }
    return normalize(v / m);
}
