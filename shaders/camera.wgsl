// Camera rays: ported to the CPU as src/cpu/camera.rs.

struct Ray {
    origin: vec3<f32>,
    dir: vec3<f32>,
}

fn camera_ray(x: u32, y: u32, offset: vec2<f32>) -> Ray {
    let sx = 2.0 * (f32(x) + offset.x) / f32(params.width) - 1.0;
    let sy = 1.0 - 2.0 * (f32(y) + offset.y) / f32(params.height);
    let dir = normalize(params.forward + sx * params.right + sy * params.up);
    return Ray(params.origin, dir);
}
