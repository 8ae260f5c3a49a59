//! Every shipped scene loads and renders at small size on the CPU path with no non-finite pixel.

mod common;

#[test]
fn every_shipped_scene_renders_small_with_finite_pixels() {
    for path in common::shipped_scenes() {
        let scene = common::load_small(&path, 48);
        let film = common::cpu(&scene);
        assert_eq!(film.non_finite_count(), 0, "{}", path.display());
        let lit = film
            .pixels
            .iter()
            .filter(|p| p.iter().any(|&c| c > 0.01))
            .count();
        // The stress scenes show one object on black: a twentieth lit still proves it is in view.
        assert!(
            lit > film.pixels.len() / 20,
            "{} is mostly black",
            path.display()
        );
    }
}

#[test]
fn the_seed_room_is_the_course_scene() {
    let s = traco::scene::load_file(&common::repo().join("scenes/seed-room.toml")).unwrap();
    assert_eq!(s.render.width, s.render.height, "square image");
    assert_eq!(s.camera.fov, 55.0);
    assert_eq!(s.lights.len(), 2);
    let mirror = s
        .instances
        .iter()
        .find(|i| matches!(i.shape, traco::scene::Shape::Sphere { .. }))
        .unwrap();
    assert_eq!(
        mirror.shape,
        traco::scene::Shape::Sphere {
            center: glam::DVec3::new(400.0, 130.0, 320.0),
            radius: 120.0
        }
    );
    assert_eq!(s.materials[mirror.material as usize].reflection, 1.0);
    assert!(s
        .materials
        .iter()
        .filter(|m| m.diffuse > 0.0)
        .all(|m| m.ambient == 0.25));
}
