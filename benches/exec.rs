//! One interpreter + simulator control tick: the box-corner program's slide phase (box pressed
//! on the floor and driven into the wall, the contact QP active every tick). Criterion gives the
//! median; a second pass times 20 000 ticks with `Instant` and prints p50/p99.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use apo::arm::sim::{SimArm, SimSettings};
use apo::arm::{Arm, HybridCommand, Setpoint};
use apo::exec::LoadedProgram;
use apo::geom::{na, Pose, Vector};
use criterion::{criterion_group, criterion_main, Criterion};

fn arm_on_floor() -> SimArm {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/exec_programs/box_corner.skill"
    ));
    let loaded = LoadedProgram::load(path, None).expect("loads");
    SimArm::new(
        loaded.geometry.held.clone(),
        loaded.geometry.environment.clone(),
        Pose::translation(0.0, 0.0, 0.5),
        SimSettings::default(),
    )
}

/// Along +x at 10 mm/s, pressing down with 5 N: the floor contact is active every tick.
fn command() -> HybridCommand {
    HybridCommand {
        linear_axes: na::Matrix3::from_columns(&[Vector::x(), -Vector::z(), -Vector::y()]),
        linear: [
            Setpoint::Velocity(10.0),
            Setpoint::Force(5.0),
            Setpoint::Velocity(0.0),
        ],
        ..HybridCommand::hold()
    }
}

fn tick(c: &mut Criterion) {
    let mut arm = arm_on_floor();
    let command = command();
    for _ in 0..500 {
        arm.command(&command).expect("settles");
    }
    let condition = |f: Vector| -f.dot(&Vector::x()) > 5.0 || f.norm() > 30.0;
    c.bench_function("exec tick (sim, floor contact)", |b| {
        b.iter(|| {
            let m = arm.command(black_box(&command)).expect("tick");
            black_box(condition(m.wrench.force))
        })
    });
    let mut arm = arm_on_floor();
    for _ in 0..500 {
        arm.command(&command).expect("settles");
    }
    let mut times: Vec<f64> = (0..20_000)
        .map(|_| {
            let start = Instant::now();
            let m = arm.command(&command).expect("tick");
            black_box(condition(m.wrench.force));
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!(
        "exec tick over 20000 ticks: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        times[times.len() / 2],
        times[times.len() * 99 / 100],
        times[times.len() - 1]
    );
}

criterion_group!(benches, tick);
criterion_main!(benches);
