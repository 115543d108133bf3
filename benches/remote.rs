//! The remote arm's cost per control period on loopback: one `command` and its `measurement`
//! reply through `arm::remote` and `arm::server` (both in this process, a thread each). On an
//! arm that does nothing (the protocol's own cost: encode, loopback TCP both ways, decode), and
//! on the simulator with the box pressed on the floor of the box-corner scene (a contact QP
//! every tick) against the same ticks in-process. A second pass times 20 000 round trips on
//! the do-nothing arm with `Instant` and prints p50/p99.

use std::hint::black_box;
use std::net::TcpListener;
use std::path::Path;
use std::time::{Duration, Instant};

use apo::arm::remote::{RemoteArm, RemoteSettings};
use apo::arm::server::{serve_session, Station};
use apo::arm::sim::{SimArm, SimSettings};
use apo::arm::{Arm, ArmError, HybridCommand, Measurement, Setpoint, Wrench};
use apo::exec::LoadedProgram;
use apo::geom::{na, Polyhedron, Pose, Vector};
use criterion::{criterion_group, criterion_main, Criterion};

struct Sim {
    held: Polyhedron,
    environment: Polyhedron,
    /// Serve [`Still`] instead of the simulator.
    still: bool,
}

/// An arm that never moves: every reply is its start measurement a period later.
struct Still {
    measurement: Measurement,
}

impl Arm for Still {
    fn period(&self) -> f64 {
        1e-3
    }

    fn measure(&mut self) -> Result<Measurement, ArmError> {
        Ok(self.measurement)
    }

    fn command(&mut self, _: &HybridCommand) -> Result<Measurement, ArmError> {
        self.measurement.time += 1e-3;
        Ok(self.measurement)
    }

    fn stop(&mut self) -> Result<(), ArmError> {
        Ok(())
    }

    fn is_stopped(&self) -> bool {
        false
    }
}

impl Station for Sim {
    fn name(&self) -> String {
        "bench".into()
    }

    fn period(&self) -> f64 {
        SimSettings::default().period
    }

    fn start(&mut self, pose: Option<Pose>) -> Result<Box<dyn Arm>, String> {
        let pose = pose.ok_or("the bench always sends a start pose")?;
        if self.still {
            return Ok(Box::new(Still {
                measurement: Measurement {
                    time: 0.0,
                    pose,
                    wrench: Wrench::default(),
                    contacts: Some(0),
                },
            }));
        }
        Ok(Box::new(SimArm::new(
            self.held.clone(),
            self.environment.clone(),
            pose,
            SimSettings::default(),
        )))
    }
}

fn geometry(still: bool) -> Sim {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/exec_programs/box_corner.skill"
    ));
    let loaded = LoadedProgram::load(path, None).expect("loads");
    Sim {
        held: loaded.geometry.held.clone(),
        environment: loaded.geometry.environment.clone(),
        still,
    }
}

/// A `serve-sim` session on a thread; the client connected and started at `start`.
fn remote(start: &Pose, still: bool) -> RemoteArm {
    let listener = TcpListener::bind("127.0.0.1:0").expect("binds");
    let address = listener.local_addr().expect("address").to_string();
    std::thread::spawn(move || {
        let (stream, _) = listener.accept().expect("a client");
        serve_session(stream, &mut geometry(still));
    });
    let settings = RemoteSettings {
        timeout: Some(Duration::from_secs(5)),
        ..RemoteSettings::default()
    };
    let mut arm = RemoteArm::connect(&address, &settings).expect("connects");
    arm.start(Some(start)).expect("starts");
    arm
}

fn local(start: &Pose) -> SimArm {
    let sim = geometry(false);
    SimArm::new(sim.held, sim.environment, *start, SimSettings::default())
}

/// Slowly back and forth along x, pressing down with 5 N (felt only on the floor).
fn command(forward: bool) -> HybridCommand {
    HybridCommand {
        linear_axes: na::Matrix3::from_columns(&[Vector::x(), -Vector::z(), -Vector::y()]),
        linear: [
            Setpoint::Velocity(if forward { 1.0 } else { -1.0 }),
            Setpoint::Force(5.0),
            Setpoint::Velocity(0.0),
        ],
        ..HybridCommand::hold()
    }
}

fn bench_arm(c: &mut Criterion, name: &str, arm: &mut dyn Arm) {
    let (forward, backward) = (command(true), command(false));
    for _ in 0..500 {
        arm.command(&forward).expect("settles");
    }
    let mut ticks = 0u64;
    c.bench_function(name, |b| {
        b.iter(|| {
            ticks += 1;
            // Turn every 2 000 periods (2 mm) so that the box stays where it started.
            let command = if (ticks / 2000).is_multiple_of(2) {
                &backward
            } else {
                &forward
            };
            black_box(arm.command(black_box(command)).expect("tick"))
        })
    });
}

fn round_trip(c: &mut Criterion) {
    let floor = Pose::translation(0.0, 0.0, 0.5);
    bench_arm(
        c,
        "remote round trip (still arm)",
        &mut remote(&floor, true),
    );
    bench_arm(
        c,
        "remote round trip (sim, floor contact)",
        &mut remote(&floor, false),
    );
    bench_arm(
        c,
        "in-process tick (sim, floor contact)",
        &mut local(&floor),
    );
    let mut arm = remote(&floor, true);
    let command = command(true);
    let mut times: Vec<f64> = (0..20_000)
        .map(|_| {
            let start = Instant::now();
            black_box(arm.command(&command).expect("tick"));
            start.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    times.sort_by(f64::total_cmp);
    println!(
        "remote round trip (still arm) over 20000 periods: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        times[times.len() / 2],
        times[times.len() * 99 / 100],
        times[times.len() - 1]
    );
}

criterion_group!(benches, round_trip);
criterion_main!(benches);
