//! One interpreter + simulator control tick on the real recording's models and states (the T-peg
//! and U-block of `examples/peg_in_hole.skill`): the simulator's tick (hand, contact detection,
//! contact QP) plus the interpreter's per-tick work (the `until` and guard conditions, and the
//! contact detection that watches a slide for its singular contact). Three phases of the task:
//! sliding the corner along the tower top, rocking between the towers, and the precise
//! insertion into the zero-clearance slot. Criterion gives the median of the sliding phase; a
//! second pass times 5 000 ticks of each phase with `Instant` and prints p50/p99 over all.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use apo::arm::sim::{SimArm, SimSettings};
use apo::arm::{Arm, HybridCommand, Setpoint};
use apo::contact;
use apo::exec::LoadedProgram;
use apo::geom::{na, Vector};
use criterion::{criterion_group, criterion_main, Criterion};

fn program() -> LoadedProgram {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/peg_in_hole.skill"
    ));
    LoadedProgram::load(path, None).expect("loads")
}

/// A phase: its name, the state the arm starts in, the hybrid command it runs, and whether the
/// interpreter watches it for a singular contact (it does in slides, not in a precise move).
fn phases() -> Vec<(&'static str, &'static str, HybridCommand, bool)> {
    let slide = HybridCommand {
        linear_axes: na::Matrix3::from_columns(&[-Vector::x(), -Vector::y(), Vector::z()]),
        linear: [
            Setpoint::Velocity(10.0),
            Setpoint::Force(3.0),
            Setpoint::Velocity(0.0),
        ],
        ..HybridCommand::hold()
    };
    let rock = HybridCommand {
        origin: na::Point3::new(0.0, 52.5, 0.0),
        linear_axes: na::Matrix3::from_columns(&[-Vector::y(), -Vector::x(), Vector::z()]),
        linear: [
            Setpoint::Force(2.0),
            Setpoint::Force(0.0),
            Setpoint::Velocity(0.0),
        ],
        angular: [
            Setpoint::Velocity(5f64.to_radians()),
            Setpoint::Velocity(0.0),
            Setpoint::Velocity(0.0),
        ],
        angular_axes: na::Matrix3::from_columns(&[Vector::z(), Vector::x(), Vector::y()]),
        ..HybridCommand::hold()
    };
    let insert = HybridCommand {
        linear_axes: na::Matrix3::from_columns(&[-Vector::y(), Vector::x(), Vector::z()]),
        linear: [
            Setpoint::Velocity(5.0),
            Setpoint::Velocity(0.0),
            Setpoint::Velocity(0.0),
        ],
        precise: true,
        ..HybridCommand::hold()
    };
    vec![
        ("slide on the tower", "corner_on_tower", slide, true),
        ("rock between the towers", "edge_on_bottom", rock, true),
        ("insert into the slot", "upright", insert, false),
    ]
}

/// One control period as the interpreter runs it.
fn tick(arm: &mut SimArm, program: &LoadedProgram, command: &HybridCommand, watch: bool) -> bool {
    let m = arm.command(black_box(command)).expect("tick");
    let until = -m.wrench.force.dot(&Vector::y()) < 1.0;
    let guard = m.wrench.force.norm() > 30.0;
    if !watch {
        return until || guard;
    }
    let geometry = &program.geometry;
    let watched = contact::detect(
        &geometry.held,
        &geometry.environment,
        &m.pose,
        geometry.analyzer.settings(),
    );
    black_box(watched.groups.len()) > 0 || until || guard
}

fn arm_at(program: &LoadedProgram, state: &str) -> SimArm {
    SimArm::new(
        program.geometry.held.clone(),
        program.geometry.environment.clone(),
        program.states[state].pose,
        SimSettings::default(),
    )
}

fn ticks(c: &mut Criterion) {
    let program = program();
    let phases = phases();
    // Criterion's many iterations would slide the corner off the tower: each batch restarts
    // the phase from its state.
    let (_, state, command, watch) = &phases[0];
    c.bench_function(
        "exec tick (real models, corner sliding on the tower)",
        |b| {
            b.iter_batched_ref(
                || {
                    let mut arm = arm_at(&program, state);
                    for _ in 0..300 {
                        tick(&mut arm, &program, command, *watch);
                    }
                    arm
                },
                |arm| tick(arm, &program, command, *watch),
                criterion::BatchSize::SmallInput,
            )
        },
    );
    let mut times: Vec<f64> = Vec::new();
    for (name, state, command, watch) in &phases {
        let mut arm = arm_at(&program, state);
        for _ in 0..300 {
            tick(&mut arm, &program, command, *watch);
        }
        let mut phase: Vec<f64> = (0..5_000)
            .map(|_| {
                let start = Instant::now();
                black_box(tick(&mut arm, &program, command, *watch));
                start.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        phase.sort_by(f64::total_cmp);
        println!(
            "exec tick, {name}: p50 {:.1} µs, p99 {:.1} µs",
            phase[phase.len() / 2],
            phase[phase.len() * 99 / 100]
        );
        times.extend(phase);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "exec tick over {} ticks of the three phases: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        times.len(),
        times[times.len() / 2],
        times[times.len() * 99 / 100],
        times[times.len() - 1]
    );
}

criterion_group!(benches, ticks);
criterion_main!(benches);
