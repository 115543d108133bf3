//! Model import: the real STEP parts, OBJ and STL (ASCII and binary) written here, and every
//! rejected input.

use std::path::{Path, PathBuf};

use apo::geom::import::{load_mesh, ImportError};
use apo::geom::{Point, TriangleMesh};

fn shared(name: &str) -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../shared/data/apo-viewer"
    ))
    .join(name)
}

/// A scratch file for this test binary (cargo keeps the directory per target).
fn scratch(name: &str, contents: &[u8]) -> PathBuf {
    let directory = Path::new(env!("CARGO_TARGET_TMPDIR")).join("observe_import");
    std::fs::create_dir_all(&directory).expect("scratch directory");
    let path = directory.join(name);
    std::fs::write(&path, contents).expect("scratch file");
    path
}

fn bounds(mesh: &TriangleMesh) -> ([f64; 3], [f64; 3]) {
    let mut low = [f64::INFINITY; 3];
    let mut high = [f64::NEG_INFINITY; 3];
    for vertex in &mesh.vertices {
        for axis in 0..3 {
            low[axis] = low[axis].min(vertex[axis]);
            high[axis] = high[axis].max(vertex[axis]);
        }
    }
    (low, high)
}

fn corners(mesh: &TriangleMesh, triangle: &[usize; 3]) -> [Point; 3] {
    triangle.map(|index| mesh.vertices[index])
}

fn area(mesh: &TriangleMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|triangle| {
            let [a, b, c] = corners(mesh, triangle);
            (b - a).cross(&(c - a)).norm() / 2.0
        })
        .sum()
}

/// Signed volume (divergence theorem): positive when the triangles face outwards.
fn volume(mesh: &TriangleMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|triangle| {
            let [a, b, c] = corners(mesh, triangle);
            a.coords.dot(&b.coords.cross(&c.coords)) / 6.0
        })
        .sum()
}

fn assert_close(actual: f64, expected: f64) {
    assert!(
        (actual - expected).abs() <= 1e-9 * expected.abs().max(1.0),
        "{actual} != {expected}"
    );
}

#[test]
fn peg_step_spans_its_profile_and_has_its_surface_area() {
    let mesh = load_mesh(&shared("peg.step")).expect("peg.step loads");
    let (low, high) = bounds(&mesh);
    assert_eq!(low, [-35.0, -35.0, -17.5]);
    assert_eq!(high, [35.0, 53.0, 17.5]);
    // T profile: stem 35 x 70 (y -35..35) plus bar 70 x 18 (y 35..53).
    let profile_area = 35.0 * 70.0 + 70.0 * 18.0; // 3710
                                                  // Perimeter, edge by edge around the profile of the README.
    let perimeter = 70.0 + 17.5 + 18.0 + 70.0 + 18.0 + 17.5 + 70.0 + 35.0; // 316
    let depth = 35.0;
    assert_close(area(&mesh), 2.0 * profile_area + perimeter * depth); // 18480
    assert_close(volume(&mesh), profile_area * depth); // 129850, outward normals
}

#[test]
fn hole_step_spans_its_profile_and_has_its_surface_area() {
    let mesh = load_mesh(&shared("hole.step")).expect("hole.step loads");
    let (low, high) = bounds(&mesh);
    assert_eq!(low, [-70.0, -53.0, -17.5]);
    assert_eq!(high, [70.0, 35.0, 17.5]);
    // U profile: base 140 x 18 (y -53..-35) plus two towers 35 x 70.
    let profile_area = 140.0 * 18.0 + 2.0 * 35.0 * 70.0; // 7420
    let perimeter =
        18.0 + 17.5 + 70.0 + 35.0 + 70.0 + 35.0 + 70.0 + 35.0 + 70.0 + 17.5 + 18.0 + 140.0; // 596
    let depth = 35.0;
    assert_close(area(&mesh), 2.0 * profile_area + perimeter * depth); // 35700
    assert_close(volume(&mesh), profile_area * depth); // 259700
}

#[test]
fn step_import_is_deterministic() {
    let first = load_mesh(&shared("hole.step")).expect("loads");
    let second = load_mesh(&shared("hole.step")).expect("loads");
    assert_eq!(first, second);
}

const CUBE_OBJ: &str = "\
# unit cube
o cube
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
";

#[test]
fn obj_quads_are_triangulated() {
    let mesh = load_mesh(&scratch("cube.obj", CUBE_OBJ.as_bytes())).expect("cube loads");
    assert_eq!(mesh.vertices.len(), 8);
    assert_eq!(mesh.triangles.len(), 12);
    assert_eq!(bounds(&mesh), ([0.0; 3], [1.0; 3]));
    assert_close(area(&mesh), 6.0);
    assert_close(volume(&mesh), 1.0);
}

#[test]
fn obj_models_in_one_file_are_merged() {
    // A second cube, shifted by 2 along x, as its own object with its own vertices.
    let mut text = CUBE_OBJ.to_string();
    text.push_str("o second\n");
    for line in CUBE_OBJ.lines().filter(|line| line.starts_with("v ")) {
        let mut coordinates = line[2..]
            .split(' ')
            .map(|c| c.parse::<f64>().expect("number"));
        let x = coordinates.next().expect("x") + 2.0;
        let (y, z) = (
            coordinates.next().expect("y"),
            coordinates.next().expect("z"),
        );
        text.push_str(&format!("v {x} {y} {z}\n"));
    }
    for line in CUBE_OBJ.lines().filter(|line| line.starts_with("f ")) {
        let shifted: Vec<String> = line[2..]
            .split(' ')
            .map(|index| (index.parse::<usize>().expect("index") + 8).to_string())
            .collect();
        text.push_str(&format!("f {}\n", shifted.join(" ")));
    }
    let mesh = load_mesh(&scratch("two_cubes.obj", text.as_bytes())).expect("loads");
    assert_eq!(mesh.vertices.len(), 16);
    assert_eq!(mesh.triangles.len(), 24);
    assert_eq!(bounds(&mesh), ([0.0; 3], [3.0, 1.0, 1.0]));
    assert_close(volume(&mesh), 2.0);
}

#[test]
fn extension_is_case_insensitive() {
    let mesh = load_mesh(&scratch("CUBE.OBJ", CUBE_OBJ.as_bytes())).expect("loads");
    assert_eq!(mesh.triangles.len(), 12);
}

/// The cube's 12 triangles, outward: the OBJ above's quads split into fans.
fn cube_triangles() -> Vec<[[f32; 3]; 3]> {
    let numbers = |line: &str| -> Vec<f32> {
        line[2..]
            .split(' ')
            .map(|n| n.parse().expect("number"))
            .collect()
    };
    let vertices: Vec<Vec<f32>> = CUBE_OBJ
        .lines()
        .filter(|l| l.starts_with("v "))
        .map(numbers)
        .collect();
    let vertex = |index: f32| {
        let v = &vertices[index as usize - 1];
        [v[0], v[1], v[2]]
    };
    CUBE_OBJ
        .lines()
        .filter(|l| l.starts_with("f "))
        .map(numbers)
        .flat_map(|quad| {
            [
                [vertex(quad[0]), vertex(quad[1]), vertex(quad[2])],
                [vertex(quad[0]), vertex(quad[2]), vertex(quad[3])],
            ]
        })
        .collect()
}

fn ascii_stl(header: &str, triangles: &[[[f32; 3]; 3]]) -> String {
    let mut text = format!("{header}\n");
    for triangle in triangles {
        text.push_str("  facet normal 0 0 0\n    outer loop\n");
        for [x, y, z] in triangle {
            text.push_str(&format!("      vertex {x} {y} {z}\n"));
        }
        text.push_str("    endloop\n  endfacet\n");
    }
    text.push_str("endsolid cube\n");
    text
}

fn binary_stl(header: &[u8], triangles: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut bytes = vec![0u8; 80];
    bytes[..header.len()].copy_from_slice(header);
    bytes.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for triangle in triangles {
        bytes.extend_from_slice(&[0u8; 12]); // normal, ignored
        for vertex in triangle {
            for coordinate in vertex {
                bytes.extend_from_slice(&coordinate.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0u8; 2]);
    }
    bytes
}

fn assert_stl_cube(mesh: &TriangleMesh) {
    // A triangle soup: three vertices per triangle, not welded.
    assert_eq!(mesh.triangles.len(), 12);
    assert_eq!(mesh.vertices.len(), 36);
    assert_eq!(bounds(mesh), ([0.0; 3], [1.0; 3]));
    assert_close(area(mesh), 6.0);
    assert_close(volume(mesh), 1.0);
}

#[test]
fn ascii_stl_loads() {
    let text = ascii_stl("solid cube", &cube_triangles());
    assert_stl_cube(&load_mesh(&scratch("cube_ascii.stl", text.as_bytes())).expect("loads"));
    // A bare `solid` line without a name is valid too.
    let text = ascii_stl("solid", &cube_triangles());
    assert_stl_cube(&load_mesh(&scratch("cube_unnamed.stl", text.as_bytes())).expect("loads"));
}

#[test]
fn binary_stl_loads_even_with_a_solid_header() {
    let bytes = binary_stl(b"binary cube", &cube_triangles());
    assert_stl_cube(&load_mesh(&scratch("cube_binary.stl", &bytes)).expect("loads"));
    let bytes = binary_stl(b"solid cube exported as binary", &cube_triangles());
    assert_stl_cube(&load_mesh(&scratch("cube_binary_solid.stl", &bytes)).expect("loads"));
}

// ---- rejected inputs ----

#[test]
fn unknown_extension_is_rejected() {
    let path = scratch("cube.ply", b"ply\n");
    match load_mesh(&path) {
        Err(ImportError::UnknownFormat {
            path: named,
            extension,
        }) => {
            assert_eq!(named, path);
            assert_eq!(extension, ".ply");
        }
        other => panic!("expected UnknownFormat, got {other:?}"),
    }
    assert!(matches!(
        load_mesh(&scratch("no_extension", b"v 0 0 0\n")),
        Err(ImportError::UnknownFormat { .. })
    ));
}

#[test]
fn missing_and_unreadable_files_are_rejected() {
    let missing = Path::new(env!("CARGO_TARGET_TMPDIR")).join("observe_import/does_not_exist.stl");
    match load_mesh(&missing) {
        Err(ImportError::Read { path, error }) => {
            assert_eq!(path, missing);
            assert_eq!(error.kind(), std::io::ErrorKind::NotFound);
        }
        other => panic!("expected Read, got {other:?}"),
    }
    let directory = Path::new(env!("CARGO_TARGET_TMPDIR")).join("observe_import/a_directory.obj");
    std::fs::create_dir_all(&directory).expect("directory");
    assert!(matches!(
        load_mesh(&directory),
        Err(ImportError::Read { .. })
    ));
}

#[test]
fn text_renamed_to_stl_is_rejected() {
    let path = scratch("notes.stl", b"These are notes about the peg, not a mesh.\n");
    let error = load_mesh(&path).expect_err("not an STL");
    assert!(matches!(error, ImportError::Stl { .. }), "{error:?}");
    assert!(error.to_string().contains("notes.stl"));
}

#[test]
fn truncated_binary_stl_is_rejected() {
    let mut bytes = binary_stl(b"binary cube", &cube_triangles());
    bytes.truncate(bytes.len() - 10);
    let error = load_mesh(&scratch("truncated.stl", &bytes)).expect_err("truncated");
    assert!(matches!(error, ImportError::Stl { .. }), "{error:?}");
}

#[test]
fn malformed_ascii_stl_is_rejected() {
    let text =
        ascii_stl("solid cube", &cube_triangles()).replacen("vertex 0 0 0", "vertex 0 zero 0", 1);
    let error = load_mesh(&scratch("bad_number.stl", text.as_bytes())).expect_err("bad number");
    assert!(matches!(error, ImportError::Stl { .. }), "{error:?}");
}

#[test]
fn stl_without_triangles_is_rejected() {
    let error = load_mesh(&scratch(
        "empty_ascii.stl",
        b"solid empty\nendsolid empty\n",
    ))
    .expect_err("empty");
    assert!(
        matches!(error, ImportError::NoTriangles { .. }),
        "{error:?}"
    );
    let error =
        load_mesh(&scratch("empty_binary.stl", &binary_stl(b"empty", &[]))).expect_err("empty");
    assert!(
        matches!(error, ImportError::NoTriangles { .. }),
        "{error:?}"
    );
}

#[test]
fn non_finite_coordinates_are_rejected() {
    let mut triangles = cube_triangles();
    triangles[3][1][2] = f32::NAN;
    match load_mesh(&scratch("nan.stl", &binary_stl(b"nan", &triangles))) {
        Err(ImportError::NonFinite { vertex, z, .. }) => {
            assert_eq!(vertex, 3 * 3 + 1);
            assert!(z.is_nan());
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    let text = CUBE_OBJ.replace("v 1 1 1", "v 1 inf 1");
    match load_mesh(&scratch("inf.obj", text.as_bytes())) {
        Err(ImportError::NonFinite { vertex, y, .. }) => {
            assert_eq!(vertex, 6);
            assert_eq!(y, f64::INFINITY);
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

#[test]
fn obj_problems_are_rejected() {
    let no_faces: String = CUBE_OBJ
        .lines()
        .filter(|l| !l.starts_with("f "))
        .collect::<Vec<_>>()
        .join("\n");
    let error = load_mesh(&scratch("no_faces.obj", no_faces.as_bytes())).expect_err("no faces");
    assert!(
        matches!(error, ImportError::NoTriangles { .. }),
        "{error:?}"
    );
    let out_of_range = CUBE_OBJ.replace("f 1 4 3 2", "f 1 4 3 20");
    let error =
        load_mesh(&scratch("out_of_range.obj", out_of_range.as_bytes())).expect_err("index");
    assert!(matches!(error, ImportError::Obj { .. }), "{error:?}");
    let bad_vertex = CUBE_OBJ.replace("v 1 1 1", "v 1 one 1");
    let error = load_mesh(&scratch("bad_vertex.obj", bad_vertex.as_bytes())).expect_err("number");
    assert!(matches!(error, ImportError::Obj { .. }), "{error:?}");
}

const STEP_HEADER: &str = "ISO-10303-21;
HEADER;
FILE_DESCRIPTION((''),'2;1');
FILE_NAME('part','2024-01-01T00:00:00',(''),(''),'','','');
FILE_SCHEMA(('AUTOMOTIVE_DESIGN'));
ENDSEC;
DATA;
";

fn step(data: &str) -> String {
    format!("{STEP_HEADER}{data}ENDSEC;\nEND-ISO-10303-21;\n")
}

#[test]
fn step_without_a_solid_is_rejected() {
    let path = scratch(
        "point.step",
        step("#1=CARTESIAN_POINT('',(0.,0.,0.));\n").as_bytes(),
    );
    assert!(matches!(
        load_mesh(&path),
        Err(ImportError::StepNoSolid { .. })
    ));
}

#[test]
fn step_syntax_errors_point_at_the_bad_entity() {
    let path = scratch(
        "syntax.step",
        step("#1=CARTESIAN_POINT('',(0.,0.,0.));\n#2=CARTESIAN_POINT('',(1.,0.,0.)) oops\n")
            .as_bytes(),
    );
    match load_mesh(&path) {
        Err(ImportError::StepSyntax {
            span: Some(span),
            source_code,
            ..
        }) => {
            let text = step(
                "#1=CARTESIAN_POINT('',(0.,0.,0.));\n#2=CARTESIAN_POINT('',(1.,0.,0.)) oops\n",
            );
            assert!(text[span.offset()..].starts_with("#2=CARTESIAN_POINT"));
            assert_eq!(source_code.name(), path.display().to_string());
        }
        other => panic!("expected StepSyntax with a span, got {other:?}"),
    }
    let path = scratch("notes.step", b"just some notes\n");
    assert!(matches!(
        load_mesh(&path),
        Err(ImportError::StepSyntax { span: Some(_), .. })
    ));
}

#[test]
fn step_entity_with_wrong_parameters_is_rejected() {
    let path = scratch(
        "entity.step",
        step("#1=CARTESIAN_POINT('',1.0);\n").as_bytes(),
    );
    match load_mesh(&path) {
        Err(ImportError::StepEntity { entity, span, .. }) => {
            assert_eq!(entity, 1);
            assert!(span.is_some());
        }
        other => panic!("expected StepEntity, got {other:?}"),
    }
}

#[test]
fn step_dangling_reference_is_rejected() {
    let path = scratch(
        "dangling.step",
        step("#1=CLOSED_SHELL('',(#99));\n").as_bytes(),
    );
    match load_mesh(&path) {
        Err(ImportError::StepReference {
            entity, missing, ..
        }) => {
            assert_eq!((entity, missing), (1, 99));
        }
        other => panic!("expected StepReference, got {other:?}"),
    }
}

#[test]
fn step_that_makes_the_reader_panic_is_an_error() {
    // The real peg with every vertex pointing at a DIRECTION instead of a CARTESIAN_POINT:
    // truck drops the vertices and then panics while tessellating.
    let text = std::fs::read_to_string(shared("peg.step")).expect("peg.step");
    let direction = text
        .lines()
        .find_map(|line| {
            line.strip_prefix('#')
                .and_then(|rest| rest.split_once("=DIRECTION("))
        })
        .map(|(id, _)| id.to_string())
        .expect("peg.step has a DIRECTION");
    let broken: String = text
        .lines()
        .map(|line| match line.split_once("=VERTEX_POINT('',#") {
            Some((head, _)) => format!("{head}=VERTEX_POINT('',#{direction});\n"),
            None => format!("{line}\n"),
        })
        .collect();
    let path = scratch("wrong_type.step", broken.as_bytes());
    let error = load_mesh(&path).expect_err("broken vertices");
    assert!(matches!(error, ImportError::StepPanic { .. }), "{error:?}");
    assert!(error.to_string().contains("wrong_type.step"));
}

#[test]
fn every_import_error_has_a_help_line() {
    use miette::Diagnostic;
    let errors = [
        load_mesh(&scratch("x.ply", b"")).expect_err("format"),
        load_mesh(Path::new("/nonexistent/x.obj")).expect_err("read"),
        load_mesh(&scratch("h.stl", b"hello")).expect_err("stl"),
        load_mesh(&scratch(
            "p.step",
            step("#1=CARTESIAN_POINT('',(0.,0.,0.));\n").as_bytes(),
        ))
        .expect_err("no solid"),
    ];
    for error in errors {
        assert!(error.help().is_some(), "{error:?} has no help");
    }
}
