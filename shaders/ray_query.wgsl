// Meshes through the adapter's ray queries (`--traversal hardware`): a BLAS per mesh and a TLAS
// over the mesh instances, built by the host (src/gpu/accel.rs), each instance's custom data its
// index in `instances`. GPU only: the CPU path walks its own BVHs. Analytic shapes stay in the
// kernel's exact loops; the nearer hit wins, an exact tie the earlier in the scene's order. The
// hit goes on as the BVH walk's would: the surface is rebuilt from the triangle's vertices and
// barycentrics, not from t.

// The nearest mesh hit before best.t, taken into best.
fn query_closest_mesh(best: ptr<function, HitRecord>, ray: Ray) {
    var rq: ray_query;
    rayQueryInitialize(&rq, mesh_tlas, RayDesc(RAY_FLAG_FORCE_OPAQUE, 0xFFu, 0.0, (*best).t, ray.origin, ray.dir));
    while rayQueryProceed(&rq) {
        count_loop();
    }
    let hit = rayQueryGetCommittedIntersection(&rq);
    // An exact tie with an analytic shape's hit goes by the scene's order, as in the loops.
    let i = hit.instance_custom_data;
    if hit.kind == RAY_QUERY_INTERSECTION_TRIANGLE && hit.t < loops_bound(*best, i) {
        *best = HitRecord(hit.t, i, hit.primitive_index, hit.barycentrics.x, hit.barycentrics.y, true);
    }
}

// The product of kt over every mesh triangle the segment crosses (t in (0, 1)): every triangle
// is a candidate (none is committed), each met once (the geometry says no duplicate any-hit).
fn query_mesh_transmittance(ray: Ray) -> f32 {
    var rq: ray_query;
    rayQueryInitialize(&rq, mesh_tlas, RayDesc(RAY_FLAG_FORCE_NO_OPAQUE, 0xFFu, 0.0, 1.0, ray.origin, ray.dir));
    var s = 1.0;
    while rayQueryProceed(&rq) {
        count_loop();
        let c = rayQueryGetCandidateIntersection(&rq);
        if c.kind == RAY_QUERY_INTERSECTION_TRIANGLE && inside_segment(c.t) {
            s *= instances[c.instance_custom_data].transmission;
            if s == 0.0 {
                rayQueryTerminate(&rq);
            }
        }
    }
    return s;
}
