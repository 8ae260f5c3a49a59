// Kernels without ray queries: their calls sit behind HAS_RAY_QUERY (false), but WGSL resolves
// every name, so the two functions of ray_query.wgsl exist here without a body that is ever run.

fn query_closest_mesh(best: ptr<function, HitRecord>, ray: Ray) {}

fn query_mesh_transmittance(ray: Ray) -> f32 {
    return 1.0;
}
