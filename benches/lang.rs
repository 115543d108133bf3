//! Parse + check of a generated 1 000-statement program, with cached hand-written facts so that
//! the language side is measured (the editor's budget: 1 ms of language work; BENCHMARKS.md).

use std::hint::black_box;

use apo::check::{
    check_source, ContactFact, ContactKind, DofIndices, FactTable, SceneInfo, StateFacts, Triple,
};
use apo::geom::{na, Point, Pose, Vector};
use apo::lang::{parse, SourceFile};
use criterion::{criterion_group, criterion_main, Criterion};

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

/// A task of `n` statements alternating make_contact and depart, with a guard and comments.
fn program(n: usize) -> String {
    let mut text = String::from(
        "scene \"scene.toml\"\nhold peg in block\n\n\
         state free = pose [0, 0, 50] mm expect t(3,0,0) r(3,0,0)\n\
         state on_top = pose [30, 0, 0] mm rot [0, 0, 0] deg expect t(2,1,0) r(1,2,0)\n\n\
         task cycle from free {\n  guard force > 30 N or torque > 2 N*m => abort \"excess force\"\n",
    );
    for i in 0..n {
        if i % 2 == 0 {
            text.push_str(&format!(
                "  make_contact dir [0, 0, -1] speed {} mm/s until force > 5 N and time < 10 s -> on_top  # {i}\n",
                5 + i % 7
            ));
        } else {
            text.push_str("  depart dir [0, 0, 1] by 10 mm speed 20 mm/s -> free\n");
        }
    }
    text.push_str("}\n");
    text
}

fn bench(c: &mut Criterion) {
    let text = program(1000);
    let scene = SceneInfo {
        path: "scene.toml".into(),
        held: "peg".into(),
        environment: "block".into(),
        objects: vec!["block".into(), "peg".into()],
    };
    // The program must check clean, or the benchmark measures error paths.
    let mut geometry = world();
    let report = check_source(
        &SourceFile::new("bench.skill", text.as_str()),
        Some(&scene),
        Some(&mut geometry),
    );
    assert!(report.report.is_empty(), "{}", report.render());
    apo::check::stdlib();

    c.bench_function("parse 1000 statements", |b| {
        b.iter(|| parse(&SourceFile::new("bench.skill", black_box(text.as_str()))))
    });
    c.bench_function("parse + check 1000 statements", |b| {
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

criterion_group!(benches, bench);
criterion_main!(benches);
