//! Parse + check of a generated 1 000-statement program, with cached hand-written facts so that
//! the language side is measured (the editor's budget: 1 ms of language work; BENCHMARKS.md);
//! and the language server's handling of an edit of a 980-statement program on the real
//! recording's geometry (its budget: diagnostics within 20 ms).

use std::hint::black_box;

use apo::check::{
    check_source, ContactFact, ContactKind, DofIndices, FactTable, SceneInfo, StateFacts, Triple,
};
use apo::geom::{na, Point, Pose, Vector};
use apo::lang::{parse, SourceFile};
use apo::lsp::diagnostics::{convert, Target};
use apo::lsp::workspace::{SceneCache, Workspace};
use criterion::{criterion_group, criterion_main, Criterion};
use std::str::FromStr;

fn facts(free: bool) -> StateFacts {
    let contacts = if free {
        vec![]
    } else {
        [[25.0, -5.0], [25.0, 5.0], [35.0, -5.0], [35.0, 5.0]]
            .iter()
            .enumerate()
            .map(|(i, [x, y])| ContactFact {
                point: Point::new(*x, *y, 0.0),
                normal: na::Unit::new_normalize(Vector::new(0.0, 0.0, 1.0)),
                group: None,
                features: (format!("v{i}"), "top".to_string()),
                kind: ContactKind::VF,
                gap: 0.0,
            })
            .collect()
    };
    let (t, r, restricted) = if free {
        (Triple::new(3, 0, 0), Triple::new(3, 0, 0), [0, 0])
    } else {
        (Triple::new(2, 1, 0), Triple::new(1, 2, 0), [1, 2])
    };
    StateFacts {
        indices: DofIndices {
            translation: t,
            rotation: r,
            restricted,
            singular: [0, 0],
        },
        contacts,
    }
}

fn world() -> FactTable {
    FactTable::new()
        .with(Pose::translation(0.0, 0.0, 50.0), facts(true))
        .with(Pose::translation(30.0, 0.0, 0.0), facts(false))
}

/// Whether every call of the generated task differs from every other (its speeds and distances
/// by thousandths), so that no check is skipped as a repeat of a call already found clean.
#[derive(Clone, Copy)]
enum Calls {
    Cycle,
    AllDistinct,
}

/// A task of `n` statements alternating make_contact and depart, with a guard and comments.
fn program(n: usize, calls: Calls) -> String {
    let mut text = String::from(
        "scene \"scene.toml\"\nhold peg in block\n\n\
         state free = pose [0, 0, 50] mm expect t(3,0,0) r(3,0,0)\n\
         state on_top = pose [30, 0, 0] mm rot [0, 0, 0] deg expect t(2,1,0) r(1,2,0)\n\n\
         task cycle from free {\n  guard force > 30 N or torque > 2 N*m => abort \"excess force\"\n",
    );
    for i in 0..n {
        let step = match calls {
            Calls::Cycle => 0.0,
            Calls::AllDistinct => i as f64 * 1e-3,
        };
        if i % 2 == 0 {
            text.push_str(&format!(
                "  make_contact dir [0, 0, -1] speed {} mm/s until force > 5 N and time < 10 s -> on_top  # {i}\n",
                (5 + i % 7) as f64 + step
            ));
        } else {
            text.push_str(&format!(
                "  depart dir [0, 0, 1] by {} mm speed 20 mm/s -> free\n",
                10.0 + step
            ));
        }
    }
    text.push_str("}\n");
    text
}

fn bench(c: &mut Criterion) {
    let scene = SceneInfo {
        path: "scene.toml".into(),
        held: "peg".into(),
        environment: "block".into(),
        objects: vec!["block".into(), "peg".into()],
    };
    apo::check::stdlib();
    for (calls, name) in [
        (Calls::Cycle, ""),
        (Calls::AllDistinct, ", no call repeated"),
    ] {
        let text = program(1000, calls);
        // The program must check clean, or the benchmark measures error paths.
        let mut geometry = world();
        let report = check_source(
            &SourceFile::new("bench.skill", text.as_str()),
            Some(&scene),
            Some(&mut geometry),
        );
        assert!(report.report.is_empty(), "{}", report.render());

        c.bench_function(&format!("parse 1000 statements{name}"), |b| {
            b.iter(|| parse(&SourceFile::new("bench.skill", black_box(text.as_str()))))
        });
        c.bench_function(&format!("parse + check 1000 statements{name}"), |b| {
            b.iter(|| {
                let mut geometry = world();
                check_source(
                    &SourceFile::new("bench.skill", black_box(text.as_str())),
                    Some(&scene),
                    Some(&mut geometry),
                )
            })
        });
    }
}

/// The peg-in-hole program (real recording's geometry) with its task repeated to 980
/// statements, as a document of the language server.
fn server_program() -> (String, String) {
    let path = std::fs::canonicalize("examples/peg_in_hole.skill").unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let task_start = text.find("task insert").unwrap();
    let (head, task) = text.split_at(task_start);
    let mut program = head.to_string();
    for i in 0..140 {
        program.push_str(&task.replacen("task insert", &format!("task insert_{i}"), 1));
        program.push('\n');
    }
    (format!("file://{}", path.display()), program)
}

/// An edit as the server handles it: apply it, check the text with the cached scene and
/// state analyses, convert the problems into the protocol's diagnostics.
fn server_edit(c: &mut Criterion) {
    let (uri, text) = server_program();
    let uri = lsp_types::Uri::from_str(&uri).unwrap();
    let mut workspace = Workspace::new(SceneCache::new(None));
    let opened = workspace.open(uri.clone(), text.clone());
    assert!(!opened.report.has_errors(), "{}", opened.report.render());
    let statements = text.matches(" -> ").count();
    assert!(statements >= 980, "{statements} statements");
    let publish = |workspace: &mut Workspace, edit: &dyn Fn(&mut String)| {
        let document = workspace.edit(&uri, edit).unwrap();
        let name = document.path.display().to_string();
        let target = Target {
            uri: &uri,
            name: &name,
            text: &document.text,
            lines: &document.lines,
        };
        convert(&document.report, &target).len()
    };
    // A keystroke that changes no pose: every state's analysis comes from the cache.
    c.bench_function("server edit, 980 statements, poses unchanged", |b| {
        let mut toggle = false;
        b.iter(|| {
            toggle = !toggle;
            let speed = if toggle {
                "speed 6 mm/s"
            } else {
                "speed 5 mm/s"
            };
            publish(&mut workspace, &|text: &mut String| {
                *text = text
                    .replacen("speed 5 mm/s", speed, 1)
                    .replacen("speed 6 mm/s", speed, 1);
            })
        })
    });
    // An edit of a state's pose (the corner on the tower, by a micrometre or so each time):
    // that state is analysed anew on the real geometry, the others come from the cache.
    let move_corner = |step: u64| {
        let pose = format!("pose [{}, 71.418, 0.723] mm", 57.106 + step as f64 * 1e-6);
        move |text: &mut String| {
            let start = text.find("state corner_on_tower = pose [").unwrap() + 24;
            let end = start + text[start..].find(" mm").unwrap() + 3;
            text.replace_range(start..end, &pose);
        }
    };
    let before = workspace.scenes.analysed();
    publish(&mut workspace, &move_corner(1));
    assert_eq!(
        workspace.scenes.analysed(),
        before + 1,
        "one state analysed per edit"
    );
    c.bench_function("server edit, 980 statements, one state moved", |b| {
        let mut step = 1u64;
        b.iter(|| {
            step += 1;
            publish(&mut workspace, &move_corner(step))
        })
    });
}

criterion_group!(benches, bench, server_edit);
criterion_main!(benches);
