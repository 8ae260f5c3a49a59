//! Every rule of the scene format: the message and the line of each error.

mod common;
use common::try_scene;
use proptest::prelude::*;

const VALID: &str = r#"[render]
width = 32
height = 24
samples = 4
sampler = "grid"

[camera]
position = [0.0, 1.0, 5.0]
look_at = [0.0, 0.0, 0.0]
fov = 50.0

[materials.m]
color = [0.5, 0.5, 0.5]

[[lights]]
position = [1.0, 4.0, 2.0]

[meshes.tri]
positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
triangles = [[0, 1, 2]]

[[objects]]
type = "sphere"
center = [0.0, 0.0, 0.0]
radius = 1.0
material = "m"
transform = [ { translate = [0.0, 0.5, 0.0] } ]

[[objects]]
type = "mesh"
mesh = "tri"
material = "m"
"#;

/// Replaces the first `from` of the valid scene and asserts the error's line and message.
fn rejects(from: &str, to: &str, line: usize, message: &str) {
    assert!(VALID.contains(from), "{from:?} is not in the valid scene");
    let text = VALID.replacen(from, to, 1);
    // Not expect_err: a scene that loads would be printed whole.
    let Err(e) = try_scene(&text) else {
        panic!("the scene should be rejected: {to:?}");
    };
    assert!(
        e.to_string().contains(message),
        "message {:?} lacks {message:?}",
        e.to_string()
    );
    assert_eq!(e.line(), Some(line), "line of {e}");
    assert!(e.to_string().starts_with("test.toml:"), "{e}");
    assert_eq!(e.to_string().lines().count(), 1, "{e}");
}

#[test]
fn the_valid_scene_loads() {
    let s = try_scene(VALID).unwrap();
    assert_eq!(s.instances.len(), 2);
    assert!(s.warnings.is_empty());
}

#[test]
fn unknown_keys_are_errors() {
    rejects(
        "fov = 50.0",
        "fov = 50.0\nzoom = 2.0",
        11,
        "unknown field `zoom`",
    );
    rejects(
        "radius = 1.0",
        "radius = 1.0\nradios = 2.0",
        26,
        "unknown field `radios`",
    );
}

#[test]
fn toml_syntax_errors_have_a_line_and_column() {
    let e = try_scene(&VALID.replacen("height = 24", "height = = 24", 1)).unwrap_err();
    assert_eq!(e.location.map(|l| l.0), Some(3), "{e}");
}

/// The parser's "duplicate key" names what is given twice: a table, or a key in one.
#[test]
fn a_table_or_key_given_twice_is_named() {
    let e = try_scene(&format!("{VALID}\n[camera]\nfov = 30.0\n")).unwrap_err();
    assert!(
        e.to_string()
            .ends_with("the table `camera` is given twice: its keys belong in one `[camera]`"),
        "{e}"
    );
    let e = try_scene(&VALID.replacen("fov = 50.0", "fov = 50.0\nfov = 40.0", 1)).unwrap_err();
    assert_eq!(e.location.map(|l| l.0), Some(11), "{e}");
    assert!(
        e.to_string()
            .ends_with("the key `fov` is given twice in its table"),
        "{e}"
    );
    let e = try_scene(&format!("{VALID}\n[materials.m]\ndiffuse = 0.5\n")).unwrap_err();
    assert!(
        e.to_string().ends_with(
            "the table `materials.m` is given twice: its keys belong in one `[materials.m]`"
        ),
        "{e}"
    );
    // Control: another syntax error keeps the parser's words.
    let e = try_scene(&VALID.replacen("height = 24", "height = = 24", 1)).unwrap_err();
    assert!(!e.to_string().contains("given twice"), "{e}");
}

#[test]
fn numbers_must_be_finite() {
    rejects("fov = 50.0", "fov = nan", 10, "fov must be a finite number");
    rejects(
        "radius = 1.0",
        "radius = inf",
        25,
        "radius must be a finite number",
    );
    rejects(
        "position = [1.0, 4.0, 2.0]",
        "position = [1.0, -inf, 2.0]",
        16,
        "three finite numbers",
    );
}

#[test]
fn radius_must_be_positive() {
    rejects(
        "radius = 1.0",
        "radius = 0.0",
        25,
        "radius must be positive",
    );
}

/// A table without a key it needs is named by its header, as an object is by its type.
#[test]
fn a_missing_key_names_its_table() {
    rejects(
        "position = [1.0, 4.0, 2.0]\n",
        "intensity = 2.0\n",
        15,
        "`[[lights]]` needs `position`",
    );
    rejects(
        "position = [0.0, 1.0, 5.0]\n",
        "",
        7,
        "`[camera]` needs `position`",
    );
    // An inline table keeps serde's words: it has no header to name.
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        "transform = [ { rotate = { degrees = 5.0 } } ]",
        27,
        "missing field `axis`",
    );
}

#[test]
fn a_light_range_must_be_positive_and_finite() {
    let at = "position = [1.0, 4.0, 2.0]";
    for (range, message) in [
        ("0.0", "light range must be positive"),
        ("-2.0", "light range must be positive"),
        ("inf", "light range must be a finite number"),
        ("nan", "light range must be a finite number"),
    ] {
        rejects(at, &format!("{at}\nrange = {range}"), 17, message);
    }
    // The control: a positive range loads.
    let s = try_scene(&VALID.replacen(at, &format!("{at}\nrange = 2.5"), 1)).unwrap();
    assert_eq!(s.lights[0].range, Some(2.5));
}

#[test]
fn box_min_must_be_below_max_on_every_axis() {
    rejects(
        "type = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
        "type = \"box\"\nmin = [0.0, 0.0, 0.0]\nmax = [1.0, 0.0, 1.0]",
        24,
        "box min must be less than max",
    );
}

#[test]
fn plane_normal_must_be_non_zero() {
    rejects(
        "type = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0",
        "type = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 0.0, 0.0]",
        25,
        "plane normal must be non-zero",
    );
}

#[test]
fn keys_of_another_shape_are_errors() {
    rejects(
        "radius = 1.0",
        "radius = 1.0\nnormal = [0.0, 1.0, 0.0]",
        26,
        "key `normal` does not belong to a sphere",
    );
}

#[test]
fn camera_position_must_differ_from_look_at() {
    rejects(
        "look_at = [0.0, 0.0, 0.0]",
        "look_at = [0.0, 1.0, 5.0]",
        9,
        "look_at must differ from position",
    );
}

#[test]
fn camera_look_at_must_be_within_a_finite_distance_of_position() {
    rejects(
        "position = [0.0, 1.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]",
        "position = [-1e308, 1.0, 5.0]\nlook_at = [1e308, 0.0, 0.0]",
        9,
        "camera look_at is too far from position: their difference overflows f64",
    );
}

/// A view whose squared lengths overflow or underflow f64 is still a view: look_at 1e200 away
/// or 1e-200 from position, an up of huge or tiny components.
#[test]
fn a_camera_at_huge_or_tiny_scales_has_a_finite_frame() {
    for (from, to) in [
        ("look_at = [0.0, 0.0, 0.0]", "look_at = [0.0, 0.0, -1e200]"),
        (
            "look_at = [0.0, 0.0, 0.0]",
            "look_at = [0.0, 1.0, 4.0]\nup = [1e-200, 1e300, 0.0]",
        ),
        (
            "position = [0.0, 1.0, 5.0]",
            "position = [0.0, 0.0, 1e-200]",
        ),
        ("fov = 50.0", "fov = 50.0\nup = [0.0, 1e-200, 0.0]"),
    ] {
        let scene = try_scene(&VALID.replacen(from, to, 1)).unwrap_or_else(|e| panic!("{to}: {e}"));
        let frame = scene.camera.frame(32, 24);
        for v in [frame.forward, frame.right, frame.up] {
            assert!(v.is_finite() && v.length() > 0.1, "{to}: {v}");
        }
    }
    // Negative control: an up along the view is refused at every scale.
    rejects(
        "fov = 50.0",
        "fov = 50.0\nup = [0.0, -1e-200, -5e-200]",
        11,
        "up must not be parallel",
    );
}

/// Vectors whose squared length overflows or underflows f64 still have a direction.
#[test]
fn a_plane_normal_or_rotate_axis_of_huge_or_tiny_components_is_a_direction() {
    for v in ["[0.0, 1e300, 1e300]", "[0.0, 1e-200, 0.0]"] {
        let plane =
            format!("[[objects]]\ntype = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = {v}\n");
        let rotate = VALID.replacen(
            "{ translate = [0.0, 0.5, 0.0] }",
            &format!("{{ rotate = {{ axis = {v}, degrees = 30.0 }} }}"),
            1,
        );
        for text in [VALID.to_string() + &plane, rotate] {
            let scene = try_scene(&text).unwrap_or_else(|e| panic!("{v}: {e}"));
            for inst in &scene.instances {
                assert!(inst.transform.object_to_world().is_finite(), "{v}");
                if let traco::scene::Shape::Plane { normal, .. } = inst.shape {
                    assert!((normal.length() - 1.0).abs() < 1e-15, "{v}: {normal}");
                }
            }
        }
    }
}

/// A table header of the wrong kind is named for what it is, not by the first field serde
/// then missed ("invalid type: map, expected i64").
#[test]
fn a_table_header_of_the_wrong_kind_is_named() {
    for (from, to, line, message) in [
        (
            "[render]",
            "[[render]]",
            1,
            "`[[render]]` makes an array of tables: a scene has one `[render]`",
        ),
        ("[camera]", "[[camera]]", 7, "a scene has one `[camera]`"),
        (
            "[materials.m]",
            "[[materials.m]]",
            12,
            "each of a scene's materials is one table, `[materials.m]`",
        ),
        (
            "[[lights]]",
            "[lights]",
            15,
            "`[lights]` is one table: a scene's lights are an array of tables",
        ),
        (
            "[[lights]]",
            "[lights.a]",
            15,
            "`[lights.a]` is one table: a scene's lights are an array of tables, each `[[lights]]`",
        ),
        (
            "[materials.m]",
            "[[materials]]",
            12,
            "a scene's materials are tables by name, each `[materials.NAME]`",
        ),
    ] {
        rejects(from, to, line, message);
    }
}

/// A value TOML cannot read is named as written, not by the parser's grammar ("invalid float,
/// expected `nan`", "string values must be quoted, expected literal string").
#[test]
fn a_value_toml_cannot_read_is_named_as_written() {
    let not_a_number = "is not a number: written like `1.5`, `-2` or `1e-3`";
    for (to, message) in [
        // A word is text left unquoted, though the parser tried `nan` or `inf` for it.
        ("fov = nope", "test.toml:10:7: `nope` is not a value".into()),
        ("fov = infinity", "`infinity` is not a value".into()),
        (
            "fov = 1.2.3",
            format!("test.toml:10:7: `1.2.3` {not_a_number}"),
        ),
        ("fov = -1..5", format!("`-1..5` {not_a_number}")),
        // The parser takes `55mm` as text, `55deg` as a float: both are one word begun as a
        // number.
        (
            "fov = 55mm",
            format!("test.toml:10:7: `55mm` {not_a_number}"),
        ),
        ("fov = 55deg", format!("`55deg` {not_a_number}")),
        ("fov =", "test.toml:10:6: a key without a value".into()),
        ("fov = # degrees", "a key without a value".into()),
        (
            "fov = 55 deg",
            "`55 deg` is not a value: a number stands alone (`1.5`), text is quoted \
             (`\"55 deg\"`), a boolean is `true` or `false`"
                .into(),
        ),
        (
            "fov = 50.0\nup = [0.0, yes, 0.0]",
            "`yes` is not a value".into(),
        ),
    ] {
        let line = if to.contains("up =") { 11 } else { 10 };
        rejects("fov = 50.0", to, line, &message);
    }
    // A name left unquoted is text, whichever letter it begins with: the parser tries `inf` or
    // `nan` for one beginning with i or n, `true` or `false` for t or f.
    for (from, word, line) in [
        ("type = \"sphere\"", "torus", 23),
        ("type = \"sphere\"", "nothing", 23),
        ("material = \"m\"\ntransform", "ivory", 26),
    ] {
        let to = from.replacen(
            &from[from.find('"').unwrap()..from.rfind('"').unwrap() + 1],
            word,
            1,
        );
        let message = format!(
            "`{word}` is not a value: a number stands alone (`1.5`), text is quoted (`\"{word}\"`)"
        );
        rejects(from, &to, line, &message);
    }
    // In an inline table a key without a value is said so too.
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        "transform = [ { scale = } ]",
        27,
        "test.toml:27:25: a key without a value",
    );
    // At the file's very end, with no newline after it, a key without a value is said so.
    let e = try_scene(&format!("{VALID}[[lights]]\nposition ="))
        .map(|_| ())
        .unwrap_err();
    assert!(e.to_string().contains("a key without a value"), "{e}");
    // Control: a number the parser reads is not said to be unreadable.
    rejects(
        "fov = 50.0",
        "fov = 500.0",
        10,
        "fov must be between 0 and 180",
    );
}

/// Of faults in two named tables, the one said is the first in the file, not the first by name:
/// serde's (an unknown key) and the loader's (a value out of range) alike, in materials,
/// textures and meshes.
#[test]
fn of_faults_in_two_named_tables_the_first_in_the_file_is_said() {
    let camera = common::camera("[0.0, 0.0, 5.0]", "[0.0, 0.0, 0.0]");
    let table = |kind: &str, name: &str, body: &str| format!("[{kind}.{name}]\n{body}\n");
    for (kind, fault, good) in [
        ("materials", "colr = 1.0", "color = [1.0, 1.0, 1.0]"),
        ("materials", "ambient = -1.0", "ambient = 0.5"),
        ("textures", "type = \"checker\"\nscale = 2.0", "type = \"checker\""),
        (
            "meshes",
            "positions = [[0.0, 0.0, 0.0]]\ntriangles = [[0, 1, 2]]",
            "positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\ntriangles = [[0, 1, 2]]",
        ),
    ] {
        let faulty = |name| table(kind, name, fault);
        // Both names in both orders: the first table in the file is at line 4.
        for (first, second) in [("zinc", "alpha"), ("alpha", "zinc")] {
            let text = format!("{camera}{}{}", faulty(first), faulty(second));
            let e = try_scene(&text).map(|_| ()).unwrap_err();
            assert_eq!(e.line().map(|l| l <= 4 + fault.lines().count()), Some(true), "{kind}, {first} first: {e}");
        }
        // Control: with the first table right, the second's fault is said, at its own line.
        let text = format!("{camera}{}{}", table(kind, "zinc", good), faulty("alpha"));
        let e = try_scene(&text).map(|_| ()).unwrap_err();
        assert!(e.line().unwrap() > 4 + good.lines().count(), "{kind}: {e}");
    }
}

#[test]
fn camera_up_must_not_be_parallel_to_the_view() {
    rejects(
        "fov = 50.0",
        "fov = 50.0\nup = [0.0, 1.0, 5.0]",
        11,
        "up must not be parallel",
    );
}

#[test]
fn fov_must_be_between_0_and_180() {
    rejects(
        "fov = 50.0",
        "fov = 180.0",
        10,
        "fov must be between 0 and 180",
    );
    rejects(
        "fov = 50.0",
        "fov = 0.0",
        10,
        "fov must be between 0 and 180",
    );
}

#[test]
fn image_size_must_be_in_range() {
    rejects("width = 32", "width = 0", 2, "width must be in 1..=16384");
    rejects(
        "height = 24",
        "height = 16385",
        3,
        "height must be in 1..=16384",
    );
}

/// A value of the wrong type is named in the format's words, not by a Rust type.
#[test]
fn a_value_of_the_wrong_type_is_named_without_rust_types() {
    let cases = [
        (
            "width = 32",
            "width = 64.0",
            2,
            "invalid type: floating point `64.0`, expected a whole number",
        ),
        (
            "width = 32",
            "width = \"x\"",
            2,
            "invalid type: string \"x\", expected a whole number",
        ),
        // A long value is said short: 1e300 in full is 301 digits.
        (
            "width = 32",
            "width = 1e300",
            2,
            "invalid type: floating point `1e300`, expected a whole number",
        ),
        (
            "width = 32",
            &format!("width = \"{}\"", "x".repeat(5000)),
            2,
            "invalid type: string \"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx … (4968 more characters)\", expected a whole number",
        ),
        (
            "width = 32",
            "width = 99999999999999999999",
            2,
            "integer `99999999999999999999` is beyond 64 bits, expected a whole number",
        ),
        (
            "fov = 50.0",
            "fov = \"wide\"",
            10,
            "invalid type: string \"wide\", expected a number",
        ),
        (
            "fov = 50.0",
            "fov = 99999999999999999999",
            10,
            "integer `99999999999999999999` is beyond 64 bits, expected a number (write it with a decimal point)",
        ),
        (
            "radius = 1.0",
            "radius = true",
            25,
            "invalid type: boolean `true`, expected a number",
        ),
        (
            "fov = 50.0",
            "fov = [50.0]",
            10,
            "invalid type: an array, expected a number",
        ),
        (
            "radius = 1.0",
            "radius = { r = 1.0 }",
            25,
            "invalid type: a table, expected a number",
        ),
        // TOML's dates and times, which serde sees as tables.
        (
            "radius = 1.0",
            "radius = 1979-05-27",
            25,
            "invalid type: a date or time `1979-05-27`, expected a number",
        ),
        (
            "width = 32",
            "width = 1979-05-27T07:32:00Z",
            2,
            "invalid type: a date or time `1979-05-27T07:32:00Z`, expected a whole number",
        ),
        // A date where a table belongs, which serde sees as a table of one private key.
        (
            "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
            "transform = [ 1979-05-27 ]",
            27,
            "invalid type: a date or time `1979-05-27`, expected a table",
        ),
        // Where a name belongs: a date, a number.
        (
            "sampler = \"grid\"",
            "sampler = 07:32:00",
            5,
            "invalid type: a date or time `07:32:00`, expected a name in quotes",
        ),
        (
            "type = \"sphere\"",
            "type = 5",
            23,
            "invalid type: `5`, expected a name in quotes",
        ),
    ];
    for (from, to, line, message) in cases {
        rejects(from, to, line, message);
        let e = try_scene(&VALID.replacen(from, to, 1))
            .unwrap_err()
            .to_string();
        for rust in ["i64", "i128", "f64", "u32"] {
            assert!(!e.contains(rust), "{e}");
        }
    }
}

#[test]
fn samples_must_be_positive() {
    rejects("samples = 4", "samples = 0", 4, "samples must be in 1..=");
}

#[test]
fn stratified_and_grid_need_a_perfect_square() {
    rejects(
        "samples = 4",
        "samples = 5",
        4,
        "needs a perfect square number of samples, not 5",
    );
    rejects(
        "sampler = \"grid\"",
        "sampler = \"halton\"",
        5,
        "unknown variant `halton`, expected one of `uniform`, `stratified`, `grid`, `adaptive`",
    );
}

/// Every kind is an enum of the format: an unknown name is refused at its place, naming the
/// names it could have been; a known one loads as that kind.
#[test]
fn kinds_are_enums_with_their_names_listed() {
    rejects(
        "type = \"sphere\"",
        "type = \"cylinder\"",
        23,
        "unknown variant `cylinder`, expected one of `sphere`, `box`, `plane`, `mesh`",
    );
    rejects(
        "fov = 50.0",
        "fov = 50.0\nfov_axis = \"diagonal\"",
        11,
        "expected `vertical` or `horizontal`",
    );
    rejects(
        "position = [1.0, 4.0, 2.0]",
        "position = [1.0, 4.0, 2.0]\nfalloff = \"linear\"",
        17,
        "expected `none` or `inverse_square`",
    );
    let s = try_scene(&VALID.replacen(
        "position = [1.0, 4.0, 2.0]",
        "position = [1.0, 4.0, 2.0]\nfalloff = \"inverse_square\"",
        1,
    ))
    .unwrap();
    assert_eq!(s.lights[0].falloff, traco::scene::Falloff::InverseSquare);
    let s = try_scene(&VALID.replacen("fov = 50.0", "fov_axis = \"horizontal\"", 1)).unwrap();
    assert_eq!(s.camera.fov_axis, traco::scene::FovAxis::Horizontal);
}

#[test]
fn used_materials_must_exist() {
    rejects(
        "material = \"m\"\ntransform",
        "material = \"steel\"\ntransform",
        26,
        "unknown material \"steel\"",
    );
    // A name is quoted as the file writes it, its quotes and backslashes escaped, so that the
    // message's own quotes stay the name's bounds.
    rejects(
        "material = \"m\"\ntransform",
        "material = 'st\"e\\el'\ntransform",
        26,
        "unknown material \"st\\\"e\\\\el\"",
    );
}

#[test]
fn used_meshes_must_exist() {
    rejects(
        "mesh = \"tri\"",
        "mesh = \"quad\"",
        31,
        "unknown mesh \"quad\"",
    );
}

#[test]
fn mesh_indices_must_be_in_range() {
    rejects(
        "triangles = [[0, 1, 2]]",
        "triangles = [[0, 1, 3]]",
        20,
        "triangle index 3 out of range",
    );
    rejects(
        "triangles = [[0, 1, 2]]",
        "triangles = [[0, -1, 2]]",
        20,
        "triangle index -1 out of range",
    );
}

#[test]
fn an_icosphere_mesh_has_its_subdivisions_in_range_and_nothing_else() {
    let ico =
        "positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\ntriangles = [[0, 1, 2]]";
    let s = try_scene(&VALID.replacen(ico, "icosphere = 2\nsmooth = true", 1)).unwrap();
    assert_eq!(s.meshes[0].triangles().len(), 320);
    assert!(s.meshes[0].normals().is_some());
    let flat = try_scene(&VALID.replacen(ico, "icosphere = 1", 1)).unwrap();
    assert!(flat.meshes[0].normals().is_none());
    rejects(ico, "icosphere = 9", 19, "icosphere subdivisions must be");
    rejects(ico, "icosphere = -1", 19, "icosphere subdivisions must be");
    rejects(
        ico,
        "icosphere = 1\ntriangles = [[0, 1, 2]]",
        20,
        "a mesh is either `icosphere`, `torus`, `file` or",
    );
    let torus = try_scene(&VALID.replacen(ico, "torus = [25, 20]", 1)).unwrap();
    assert_eq!(torus.meshes[0].triangles().len(), 1000);
    rejects(ico, "torus = [2, 20]", 19, "torus = [ring, tube] needs");
    rejects(
        ico,
        "torus = [5000, 2000]",
        19,
        "torus = [ring, tube] needs",
    );
    rejects(ico, "torus = [9, 9]\nicosphere = 1", 20, "a mesh is either");
    rejects(
        "triangles = [[0, 1, 2]]",
        "triangles = [[0, 1, 2]]\nsmooth = true",
        21,
        "`smooth` belongs to `icosphere`",
    );
}

#[test]
fn shadows_is_a_boolean_that_defaults_to_on() {
    assert!(try_scene(VALID).unwrap().render.shadows);
    let off = try_scene(&VALID.replacen("width = 32", "width = 32\nshadows = false", 1)).unwrap();
    assert!(!off.render.shadows);
    rejects(
        "width = 32",
        "width = 32\nshadows = 1",
        3,
        "expected a boolean",
    );
}

#[test]
fn bvh_and_the_adaptive_sampler_are_render_settings() {
    let s = try_scene(VALID).unwrap();
    assert!(s.render.bvh);
    assert_eq!(s.render.adaptive_threshold, 1.0 / 20.0);
    let text = VALID.replacen(
        "samples = 4\nsampler = \"grid\"",
        "samples = 16\nsampler = \"adaptive\"\nbvh = false\nadaptive_threshold = 0.1",
        1,
    );
    let s = try_scene(&text).unwrap();
    assert!(!s.render.bvh);
    assert_eq!(s.render.sampler, traco::scene::SamplerKind::Adaptive);
    assert_eq!(s.render.adaptive_threshold, 0.1);
    rejects("width = 32", "width = 32\nbvh = 0", 3, "expected a boolean");
    rejects(
        "samples = 4\nsampler = \"grid\"",
        "samples = 9\nsampler = \"adaptive\"",
        4,
        "needs samples = (2m)²",
    );
    rejects(
        "width = 32",
        "width = 32\nadaptive_threshold = 2.0",
        3,
        "adaptive_threshold must be in 0..=1",
    );
}

/// Where two settings are at fault, the one said is the one placed: the first in
/// `check_settings`' order, at its own key.
#[test]
fn of_two_faulty_settings_the_one_said_is_at_its_key() {
    let settings = |extra: &str| format!("width = 32\n{extra}");
    rejects(
        "width = 32",
        &settings("min_weight = 2.0\nexposure = 0.0"),
        4,
        "exposure must be positive",
    );
    rejects(
        "width = 32",
        &settings("exposure = 0.0\nmin_weight = 2.0"),
        3,
        "exposure must be positive",
    );
    rejects(
        "samples = 4",
        "samples = 3\nexposure = 0.0",
        4,
        "needs a perfect square number of samples, not 3",
    );
    rejects(
        "width = 32",
        &settings("min_weight = 2.0\nadaptive_threshold = 2.0"),
        4,
        "adaptive_threshold must be in 0..=1",
    );
    // Without `samples`, a sample count the sampler cannot take is said at `sampler`.
    rejects(
        "samples = 4\nsampler = \"grid\"",
        "sampler = \"adaptive\"\nexposure = 0.0",
        4,
        "needs samples = (2m)²",
    );
    // min_weight alone, as the control: at its own line.
    rejects(
        "width = 32",
        &settings("min_weight = 2.0"),
        3,
        "min_weight must be in 0..=1",
    );
}

#[test]
fn matrices_must_be_affine_and_invertible() {
    let m = "transform = [ { matrix = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.5, 1.0]] } ]";
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        m,
        27,
        "matrix must be affine",
    );
    let singular = "transform = [ { matrix = [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]] } ]";
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        singular,
        27,
        "transform is not invertible",
    );
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        "transform = [ { scale = 0.0 } ]",
        27,
        "not invertible",
    );
    // Two scales that are finite each and overflow together: no singularity, and said so.
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        "transform = [ { scale = 1e200 }, { scale = 1e200 } ]",
        27,
        "transform overflows f64",
    );
    // Two that shrink space past f64's range: the inverse overflows, which is no singularity.
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        "transform = [ { scale = 1e-160 }, { scale = 1e-160 } ]",
        27,
        "transform's inverse overflows f64",
    );
}

#[test]
fn each_transform_step_has_one_key() {
    rejects(
        "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
        "transform = [ { translate = [0.0, 0.5, 0.0], rotate_x = 3.0 } ]",
        27,
        "exactly one key",
    );
}

#[test]
fn zero_area_triangles_are_dropped_with_a_counting_warning() {
    let text = VALID.replacen(
        "triangles = [[0, 1, 2]]",
        "triangles = [[0, 1, 2], [0, 0, 1], [1, 1, 1]]",
        1,
    );
    let s = try_scene(&text).unwrap();
    assert_eq!(s.meshes[0].triangles().len(), 1);
    assert_eq!(
        s.warnings,
        vec!["mesh \"tri\": dropped 2 zero-area triangle(s)".to_string()]
    );
}

#[test]
fn energy_adding_materials_are_warned_about() {
    let s = try_scene(&VALID.replacen(
        "color = [0.5, 0.5, 0.5]",
        "reflection = 0.7\ntransmission = 0.6",
        1,
    ))
    .unwrap();
    assert_eq!(
        s.energy_warnings(),
        vec!["material \"m\": reflection + transmission = 1.3 > 1 adds energy".to_string()]
    );
    // At the material's name in its table's header, `[materials.m]` on line 12.
    assert_eq!(s.energy_warnings()[0].location, Some((12, 12)));
    assert_eq!(s.warnings, Vec::<String>::new());
    // Without secondary rays, or on a material no object wears, it adds nothing: no warning.
    let flat = VALID
        .replacen(
            "color = [0.5, 0.5, 0.5]",
            "reflection = 0.7\ntransmission = 0.6",
            1,
        )
        .replacen("[render]\n", "[render]\nmax_depth = 0\n", 1);
    assert_eq!(
        try_scene(&flat).unwrap().energy_warnings(),
        Vec::<String>::new()
    );
    let unworn = format!("{VALID}\n[materials.spare]\nreflection = 0.9\ntransmission = 0.9\n");
    assert_eq!(
        try_scene(&unworn).unwrap().energy_warnings(),
        Vec::<String>::new()
    );
}

/// A light shut inside an opaque sphere or box, where it lights only the inside, is warned of
/// at the light; one inside glass, on a surface or outside is not.
#[test]
fn a_light_shut_in_an_opaque_shape_is_warned_of() {
    let scene = |light: &str, object: &str| {
        let text = format!(
            "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [materials.glass]\ntransmission = 0.5\n\
             [[lights]]\nposition = {light}\n[[objects]]\n{object}\n"
        );
        let mut w = try_scene(&text).unwrap().warnings;
        // The glass is worn in one case only.
        w.retain(|w| w.contains("light"));
        w
    };
    let sphere = "type = \"sphere\"\ncenter = [0.0, 0.0, 0.0]\nradius = 1.0";
    let w = scene("[0.0, 0.5, 0.0]", sphere);
    assert_eq!(
        w,
        ["the light is inside the opaque sphere at line 8: it lights only the sphere's inside"]
    );
    assert_eq!(w[0].location, Some((6, 1)));
    // A box placed by a transform: inside once moved there.
    let moved = "type = \"box\"\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, 1.0]\n\
                 transform = [{ scale = 0.5 }, { translate = [3.0, 0.0, 0.0] }]";
    assert_eq!(scene("[3.2, 0.0, 0.0]", moved).len(), 1);
    // Controls: outside it, on the sphere's surface, and inside glass.
    assert_eq!(scene("[0.2, 0.0, 0.0]", moved), Vec::<String>::new());
    assert_eq!(scene("[0.0, 1.0, 0.0]", sphere), Vec::<String>::new());
    let glass = format!("{sphere}\nmaterial = \"glass\"");
    assert_eq!(scene("[0.0, 0.5, 0.0]", &glass), Vec::<String>::new());
    // Nor without shadow rays, where a light shines through every surface.
    let text = format!(
        "[render]\nshadows = false\n[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
         [[lights]]\nposition = [0.0, 0.5, 0.0]\n[[objects]]\n{sphere}\n"
    );
    assert_eq!(try_scene(&text).unwrap().warnings, Vec::<String>::new());
}

/// A message says what is wrong, not what follows from it: an up of zero is no direction (not
/// one parallel to the view), a mesh without triangles has none (not none of non-zero area),
/// an empty file name names no file (not the folder).
#[test]
fn a_message_says_what_is_wrong_not_what_follows() {
    let camera = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n";
    let e = try_scene(&format!("{camera}up = [0.0, 0.0, 0.0]\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("4:6: camera up must be non-zero"), "{e}");
    let e = try_scene(&format!("{camera}up = [0.0, 0.0, 1.0]\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("camera up must not be parallel"), "{e}");
    let mesh = "[meshes.m]\npositions = [[0.0, 0.0, 0.0]]\ntriangles = []\n";
    let e = try_scene(&format!("{camera}{mesh}"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("4:9: mesh \"m\" has no triangles"), "{e}");
    for table in [
        "[meshes.m]\nfile = \"\"\n",
        "[textures.t]\ntype = \"image\"\nfile = \"\"\n",
        "[[imports]]\nfile = \"\"\n",
    ] {
        let e = try_scene(&format!("{camera}{table}"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`file` is empty: name a file, from the scene's folder"),
            "{table}: {e}"
        );
    }
}

/// What renders black though the file seems to ask for light is said: a light of colour or
/// intensity 0, a scene nothing lights, a material of the ambient term alone without
/// `ambient_light`.
#[test]
fn what_renders_black_unlit_is_warned_of() {
    let scene = |render: &str, lights: &str, material: &str| {
        let text = format!(
            "[render]\n{render}\n[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
             [materials.m]\n{material}\n{lights}\n[[objects]]\ntype = \"sphere\"\n\
             center = [0.0, 0.0, 0.0]\nradius = 1.0\nmaterial = \"m\"\n"
        );
        let s = try_scene(&text).unwrap();
        s.warnings
            .iter()
            .map(|w| (w.text.clone(), w.location))
            .collect::<Vec<_>>()
    };
    let lit = "[[lights]]\nposition = [1.0, 2.0, 3.0]";
    let nothing = "nothing lights the scene: no light gives light and `ambient_light` is 0, so \
                   every surface is black but for the background it reflects or transmits";
    assert_eq!(scene("", "", ""), [(nothing.to_string(), None)]);
    let dark = format!("{lit}\nintensity = 0.0");
    assert_eq!(
        scene("", &dark, ""),
        [
            (
                "the light's color × intensity is 0: it lights nothing".to_string(),
                Some((8, 1))
            ),
            (nothing.to_string(), None)
        ]
    );
    let black = format!("{lit}\ncolor = [0.0, 0.0, 0.0]");
    let said: Vec<String> = scene("", &black, "").into_iter().map(|w| w.0).collect();
    assert_eq!(
        said,
        [
            "the light's color × intensity is 0: it lights nothing",
            nothing
        ]
    );
    // Lights a glTF import brings light the scene (still-life.glb has two).
    let text = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n\
                [[imports]]\nfile = \"still-life.glb\"\n";
    let imported = try_scene(text).unwrap();
    assert_eq!(imported.lights.len(), 2);
    assert!(
        !imported.warnings.iter().any(|w| w.contains("light")),
        "{:?}",
        imported.warnings
    );
    let glow = "ambient = 1.0\ndiffuse = 0.0";
    assert_eq!(
        scene("", lit, glow),
        [(
            "material \"m\" has only an ambient term, and `ambient_light` is 0: it is black \
             (give [render] an ambient_light)"
                .to_string(),
            Some((6, 12))
        )]
    );
    // Controls: an ambient light lights either; a light and a diffuse material; a dark light
    // beside a bright one is said alone.
    let ambient = "ambient_light = [0.2, 0.2, 0.2]";
    assert_eq!(scene(ambient, "", glow), []);
    assert_eq!(scene("", lit, ""), []);
    assert_eq!(scene("", &format!("{dark}\n{lit}"), "").len(), 1);
}

#[test]
fn a_missing_obj_file_names_the_file() {
    let text = VALID.replacen(
        "positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\ntriangles = [[0, 1, 2]]",
        "file = \"meshes/nowhere.obj\"",
        1,
    );
    let e = try_scene(&text).unwrap_err();
    assert!(e.to_string().contains("nowhere.obj"), "{e}");
    assert_eq!(e.line(), Some(19));
}

/// An OBJ mesh whose faces give no triangle names its file too: the fault is the file's.
#[test]
fn an_obj_of_no_usable_triangles_names_its_file() {
    let dir = common::temp_dir("obj-degenerate");
    std::fs::write(dir.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    let with = |file: &str| {
        VALID.replacen(
            "positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]\ntriangles = [[0, 1, 2]]",
            &format!("file = \"{file}\""),
            1,
        )
    };
    let load = |text: &str| traco::scene::load_str(text, std::path::Path::new("test.toml"), &dir);
    let e = load(&with("flat.obj")).unwrap_err().to_string();
    assert!(
        e.contains(&format!(
            "mesh \"tri\" (from OBJ file {}) has no triangle of non-zero, finite area",
            dir.join("flat.obj").display()
        )),
        "{e}"
    );
    // The control: an inline mesh has no file to name.
    let e = load(&VALID.replacen(
        "[0.0, 1.0, 0.0]]\ntriangles",
        "[2.0, 0.0, 0.0]]\ntriangles",
        1,
    ));
    let e = e.unwrap_err().to_string();
    assert!(
        e.contains("mesh \"tri\" has no triangle of non-zero"),
        "{e}"
    );
}

#[test]
fn a_missing_camera_is_an_error() {
    let text = VALID.replacen("[camera]", "[notcamera]", 1);
    assert!(try_scene(&text).is_err());
    let no_camera: String = VALID
        .lines()
        .filter(|l| {
            !l.starts_with("position = [0.0, 1.0")
                && !l.starts_with("look_at")
                && !l.starts_with("fov")
                && *l != "[camera]"
        })
        .collect::<Vec<_>>()
        .join("\n");
    assert!(try_scene(&no_camera)
        .unwrap_err()
        .to_string()
        .contains("missing [camera]"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// Mutated scenes load or are rejected with a located one-line error; they never panic.
    #[test]
    fn mutated_scenes_never_panic(pos in 0usize..VALID.len(), len in 0usize..12, insert in "[ -~]{0,8}") {
        let mut start = pos;
        while !VALID.is_char_boundary(start) { start -= 1; }
        let mut end = (start + len).min(VALID.len());
        while !VALID.is_char_boundary(end) { end -= 1; }
        let text = format!("{}{}{}", &VALID[..start], insert, &VALID[end..]);
        if let Err(e) = try_scene(&text) {
            prop_assert!(e.to_string().starts_with("test.toml"));
            prop_assert_eq!(e.to_string().lines().count(), 1);
        }
    }

    #[test]
    fn extreme_numbers_never_panic(v in prop::num::f64::ANY, which in 0usize..6) {
        let keys = ["fov = 50.0", "radius = 1.0", "width = 32", "position = [1.0, 4.0, 2.0]", "center = [0.0, 0.0, 0.0]", "translate = [0.0, 0.5, 0.0]"];
        let value = if which == 3 || which == 4 || which == 5 { format!("[{v:e}, 1.0, {v:e}]") } else { format!("{v:e}") };
        let key = keys[which].split(" = ").next().unwrap();
        let text = VALID.replacen(keys[which], &format!("{key} = {value}"), 1);
        // It loads, or it is refused with one line at its place; never a panic.
        if let Err(e) = try_scene(&text) {
            prop_assert!(e.to_string().starts_with("test.toml:"), "{}", e);
            prop_assert_eq!(e.to_string().lines().count(), 1);
        }
    }
}

/// Arrays of a fixed length refuse extra elements as they refuse missing ones: a fourth
/// coordinate is a typing slip, never silently dropped.
#[test]
fn fixed_length_arrays_must_have_exactly_their_length() {
    let long = "invalid length 4, expected an array of length 3";
    rejects(
        "position = [0.0, 1.0, 5.0]",
        "position = [0.0, 1.0, 5.0, 9.0]",
        8,
        long,
    );
    rejects(
        "color = [0.5, 0.5, 0.5]",
        "color = [0.5, 0.5, 0.5, 1.0]",
        13,
        long,
    );
    rejects(
        "triangles = [[0, 1, 2]]",
        "triangles = [[0, 1, 2, 0]]",
        20,
        long,
    );
    rejects(
        "[1.0, 0.0, 0.0], [0.0, 1.0",
        "[1.0, 0.0, 0.0, 1.0], [0.0, 1.0",
        19,
        long,
    );
    rejects(
        "{ translate = [0.0, 0.5, 0.0] }",
        "{ matrix = [[1, 0, 0, 0, 5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]] }",
        27,
        "invalid length 5, expected an array of length 4",
    );
    rejects(
        "{ translate = [0.0, 0.5, 0.0] }",
        "{ matrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 1]] }",
        27,
        "invalid length 5, expected an array of length 4",
    );
    // Too short, as before.
    rejects(
        "position = [0.0, 1.0, 5.0]",
        "position = [0.0, 1.0]",
        8,
        "invalid length 2, expected an array of length 3",
    );
}

#[test]
fn material_weights_are_bounded_like_colours() {
    for k in [
        "ambient",
        "diffuse",
        "specular",
        "reflection",
        "transmission",
    ] {
        rejects(
            "color = [0.5, 0.5, 0.5]",
            &format!("color = [0.5, 0.5, 0.5]\n{k} = 1e308"),
            14,
            &format!("{k} must be at most 1e18"),
        );
    }
    // At the bound it loads (with a warning where it adds energy).
    let text = VALID.replacen(
        "color = [0.5, 0.5, 0.5]",
        "color = [0.5, 0.5, 0.5]\ndiffuse = 1e18",
        1,
    );
    assert!(try_scene(&text).is_ok());
}

#[test]
fn a_scale_is_a_number_or_three() {
    let scale = "{ translate = [0.0, 0.5, 0.0] }";
    for bad in ["[1.0, 1.0]", "[1.0, 1.0, 1.0, 1.0]", "\"big\""] {
        rejects(
            scale,
            &format!("{{ scale = {bad} }}"),
            27,
            "scale must be a number or an array of length 3",
        );
    }
    // Negative control: both forms load.
    for good in ["2.0", "[1.0, 2.0, 3.0]"] {
        let text = VALID.replacen(scale, &format!("{{ scale = {good} }}"), 1);
        assert!(try_scene(&text).is_ok(), "{good}");
    }
}

/// A value of the wrong type where a table belongs names the table the format expects, not a
/// type of traco's source.
#[test]
fn a_table_of_the_wrong_type_is_named_in_the_formats_terms() {
    for (from, to, line, expected) in [
        (
            "[materials.m]\ncolor",
            "[materials]\nm = 1\n[materials.n]\ncolor",
            13,
            "expected a material table",
        ),
        (
            "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
            "transform = [ { rotate = 1 } ]",
            27,
            "expected a rotation",
        ),
        (
            "transform = [ { translate = [0.0, 0.5, 0.0] } ]",
            "transform = [ 1 ]",
            27,
            "expected a transform step",
        ),
        (
            "[meshes.tri]\npositions",
            "[meshes]\nq = \"x\"\n[meshes.tri]\npositions",
            19,
            "expected a mesh table",
        ),
    ] {
        rejects(from, to, line, expected);
    }
    // No name from traco's source is left in the message.
    let text = VALID.replacen(
        "[materials.m]\ncolor",
        "[materials]\nm = 1\n[materials.n]\ncolor",
        1,
    );
    let message = try_scene(&text).unwrap_err().to_string();
    assert!(!message.contains("Raw"), "{message}");
}
