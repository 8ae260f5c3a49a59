fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let mut s = traco::scene::load_file(a[0].as_ref()).map_err(|e| anyhow::anyhow!("{e}"))?;
    s.render.width = a[1].parse()?;
    s.render.height = a[2].parse()?;
    let (x, y): (u32, u32) = (a[3].parse()?, a[4].parse()?);
    let frame = traco::cpu::camera::CameraFrame::new(&s.camera, s.render.width, s.render.height);
    let set = traco::cpu::sampler::SamplerSettings::of(&s.render);
    for k in 0..s.render.samples {
        let off = traco::cpu::sampler::sample_offset(y * s.render.width + x, k, &set);
        let ray = traco::cpu::camera::camera_ray(&frame, x, y, off);
        let hit = traco::cpu::intersect::closest_hit(&s, &ray, f64::INFINITY);
        if let Some(h) = hit {
            let surf = traco::cpu::intersect::surface_at(&s, &ray, &h);
            println!(
                "sample {k} {off:?}: instance {} t {} p {:?} ng {:?}",
                h.instance, h.t, surf.point, surf.geometric_normal
            );
            for l in &s.lights {
                let n = traco::cpu::shade::side_of(surf.geometric_normal, l.position - surf.point);
                let o = traco::cpu::offset::offset_ray_origin(surf.point, n);
                println!(
                    "   shadow {}",
                    traco::cpu::intersect::shadow_transmittance(&s, o, l.position)
                );
            }
        }
    }
    Ok(())
}
