//! `dof::analyze` on the recording's seated T-peg state (20 contacts) and on a face on a face
//! (4 contacts) — both settled without an LP — and on a triangular peg in its hole, where no
//! two walls oppose and both cone LPs run.

use std::hint::black_box;

use apo::dof::{analyze, motion_spaces, PointContact};
use apo::geom::{Point, Vector};
use criterion::{criterion_group, criterion_main, Criterion};

/// The 4 corners of the rectangle `axis = at`, `[lo, hi]` in the other two axes, normal `n`.
fn face(axis: usize, at: f64, lo: [f64; 2], hi: [f64; 2], n: [f64; 3]) -> Vec<PointContact> {
    let others: Vec<usize> = (0..3).filter(|&i| i != axis).collect();
    let mut out = Vec::new();
    for a in [lo[0], hi[0]] {
        for b in [lo[1], hi[1]] {
            let mut p = [0.0; 3];
            p[axis] = at;
            p[others[0]] = a;
            p[others[1]] = b;
            out.push(PointContact::new(Point::from(p), Vector::from(n)));
        }
    }
    out
}

/// T-peg (stem x∈[-17.5,17.5], y∈[-35,35], bar y∈[35,53], z∈[-17.5,17.5]) seated in its U-slot.
fn t_peg_seated() -> Vec<PointContact> {
    let z = 17.5;
    [
        face(1, -35.0, [-17.5, -z], [17.5, z], [0.0, 1.0, 0.0]),
        face(0, -17.5, [-35.0, -z], [35.0, z], [1.0, 0.0, 0.0]),
        face(0, 17.5, [-35.0, -z], [35.0, z], [-1.0, 0.0, 0.0]),
        face(1, 35.0, [-35.0, -z], [-17.5, z], [0.0, 1.0, 0.0]),
        face(1, 35.0, [17.5, -z], [35.0, z], [0.0, 1.0, 0.0]),
    ]
    .concat()
}

fn face_on_face() -> Vec<PointContact> {
    face(2, 0.0, [0.0, 0.0], [40.0, 40.0], [0.0, 0.0, 1.0])
}

/// A triangular prism peg in a through hole: 3 walls at 120°, 4 contacts each.
fn triangular_peg() -> Vec<PointContact> {
    let (d, a) = (10.0, 15.0);
    let mut out = Vec::new();
    for k in 0..3 {
        let theta = (90.0 + 120.0 * f64::from(k)).to_radians();
        let n = Vector::new(theta.cos(), theta.sin(), 0.0);
        let tangent = Vector::new(-theta.sin(), theta.cos(), 0.0);
        for s in [-a, a] {
            for z in [0.0, 50.0] {
                let p = -d * n + s * tangent + Vector::new(0.0, 0.0, z);
                out.push(PointContact::new(Point::from(p), n));
            }
        }
    }
    out
}

fn bench(c: &mut Criterion) {
    let seated = t_peg_seated();
    let flat = face_on_face();
    assert_eq!(
        analyze(&seated, &[]).map(|i| i.to_string()).ok().as_deref(),
        Some("t(1,1,1) r(0,1,2) restricted(2,3)")
    );
    c.bench_function("analyze/t_peg_seated", |b| {
        b.iter(|| analyze(black_box(&seated), &[]))
    });
    c.bench_function("analyze/face_on_face", |b| {
        b.iter(|| analyze(black_box(&flat), &[]))
    });
    let triangular = triangular_peg();
    c.bench_function("analyze/triangular_peg_two_lps", |b| {
        b.iter(|| analyze(black_box(&triangular), &[]))
    });
    c.bench_function("motion_spaces/t_peg_seated", |b| {
        b.iter(|| motion_spaces(black_box(&seated)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
