//! The control tick on the real recording's models (the T-peg and U-block of
//! `examples/peg_in_hole.skill`), with friction and a held part 0.2 mm smaller than its model.
//!
//! Criterion gives the median of the simulator's tick (hand, contact detection, contact step
//! with friction cones) while the corner slides along the tower top at μ 0.3, and while the peg
//! is seated in the slot and pressed into its floor (among the most contact candidates). A second pass runs
//! the whole program through the interpreter at μ 0, 0.3 and 0.6 and times every control period
//! from one command's return to the next's: the interpreter's work (conditions, watches,
//! recovery decisions) plus the simulator's tick, i.e. what a real arm's period must hold. It
//! prints p50/p99/max per friction and over all.

use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

use apo::arm::sim::{SimArm, SimSettings};
use apo::arm::world::{World, WorldOptions};
use apo::arm::{Accuracy, Arm, ArmError, HybridCommand, Measurement, Setpoint};
use apo::exec::{self, LoadedProgram, RunOptions};
use apo::geom::{na, Vector};
use criterion::{criterion_group, criterion_main, Criterion};

fn program() -> LoadedProgram {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/peg_in_hole.skill"
    ));
    LoadedProgram::load(path, None).expect("loads")
}

/// The slide of the corner along the tower top (−x, pressing 3 N down), from `corner_on_tower`.
fn slide() -> HybridCommand {
    HybridCommand {
        linear_axes: na::Matrix3::from_columns(&[-Vector::x(), -Vector::y(), Vector::z()]),
        linear: [
            Setpoint::Velocity(10.0),
            Setpoint::Force(3.0),
            Setpoint::Velocity(0.0),
        ],
        ..HybridCommand::hold()
    }
}

/// Pressing the seated peg into the slot's floor (−y) with 8 N, compliant across, the
/// orientation held.
fn press() -> HybridCommand {
    HybridCommand {
        linear_axes: na::Matrix3::from_columns(&[Vector::x(), -Vector::y(), Vector::z()]),
        linear: [
            Setpoint::Force(0.0),
            Setpoint::Force(8.0),
            Setpoint::Force(0.0),
        ],
        ..HybridCommand::hold()
    }
}

/// The simulator of `program`'s parts at friction `mu` and 0.2 mm clearance, its object at `start`.
fn arm(program: &LoadedProgram, mu: f64, start: apo::geom::Pose) -> SimArm {
    let options = WorldOptions {
        friction: Some(mu),
        clearance: 0.2,
        parts: None,
    };
    let world = World::new(&program.geometry.parts, &options).expect("the world");
    SimArm::in_world(&world, start, SimSettings::default())
}

/// An arm that times each control period, from one command's return to the next's.
struct Timed {
    arm: SimArm,
    last: Option<Instant>,
    periods: Vec<f64>,
}

impl Arm for Timed {
    fn period(&self) -> f64 {
        self.arm.period()
    }
    fn measure(&mut self) -> Result<Measurement, ArmError> {
        self.arm.measure()
    }
    fn command(&mut self, command: &HybridCommand) -> Result<Measurement, ArmError> {
        let measurement = self.arm.command(command);
        let now = Instant::now();
        if let Some(last) = self.last {
            self.periods.push((now - last).as_secs_f64() * 1e6);
        }
        self.last = Some(now);
        measurement
    }
    fn stop(&mut self) -> Result<(), ArmError> {
        // The time between tasks is no control period.
        self.last = None;
        self.arm.stop()
    }
    fn is_stopped(&self) -> bool {
        self.arm.is_stopped()
    }
    fn accuracy(&self) -> Accuracy {
        self.arm.accuracy()
    }
}

fn percentile(sorted: &[f64], p: usize) -> f64 {
    sorted[(sorted.len() * p / 100).min(sorted.len() - 1)]
}

fn ticks(c: &mut Criterion) {
    let mut program = program();
    let start = program.states["corner_on_tower"].pose;
    // Criterion's many iterations would slide the corner off the tower: each batch restarts
    // from the state, 300 ticks into the slide.
    c.bench_function(
        "sim tick with friction 0.3 (real models, corner sliding on the tower)",
        |b| {
            b.iter_batched_ref(
                || {
                    let mut arm = arm(&program, 0.3, start);
                    for _ in 0..300 {
                        arm.command(&slide()).expect("tick");
                    }
                    arm
                },
                |arm| black_box(arm.command(black_box(&slide())).expect("tick")),
                criterion::BatchSize::SmallInput,
            )
        },
    );
    // The peg seated in the slot, pressed into its floor: among the most contact candidates of
    // the task, where contact detection costs most.
    let seated = program.states["seated"].pose;
    let mut seated_contacts = None;
    c.bench_function(
        "sim tick with friction 0.3 (real models, peg seated, pressed into the slot floor)",
        |b| {
            b.iter_batched_ref(
                || {
                    let mut arm = arm(&program, 0.3, seated);
                    for _ in 0..300 {
                        arm.command(&press()).expect("tick");
                    }
                    seated_contacts = arm.measure().expect("measure").contacts;
                    arm
                },
                |arm| black_box(arm.command(black_box(&press())).expect("tick")),
                criterion::BatchSize::SmallInput,
            )
        },
    );
    println!("seated and pressed: {seated_contacts:?} point contacts");
    let mut all: Vec<f64> = Vec::new();
    for mu in [0.0, 0.3, 0.6] {
        let task = program.task(None).expect("a task").clone();
        let begin = program.start_pose(&task).expect("start");
        let mut timed = Timed {
            arm: arm(&program, mu, begin),
            last: None,
            periods: Vec::new(),
        };
        let report = exec::run(&mut program, &mut timed, &RunOptions::default()).expect("runs");
        assert!(report.success, "at μ {mu}: {:?}", report.failure);
        let clarabel = timed.arm.clarabel_ticks();
        let mut periods = timed.periods;
        periods.sort_by(f64::total_cmp);
        println!(
            "exec tick, peg_in_hole.skill at μ {mu} ({} periods, {clarabel} through clarabel): p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
            periods.len(),
            percentile(&periods, 50),
            percentile(&periods, 99),
            periods[periods.len() - 1]
        );
        all.extend(periods);
    }
    all.sort_by(f64::total_cmp);
    println!(
        "exec tick over all {} periods: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        all.len(),
        percentile(&all, 50),
        percentile(&all, 99),
        all[all.len() - 1]
    );
}

criterion_group!(benches, ticks);
criterion_main!(benches);
