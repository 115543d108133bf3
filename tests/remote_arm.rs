//! The remote arm end to end: programs run through `apo serve-sim` over loopback give exactly
//! what the in-process simulator gives, and a misbehaving arm (a test server written here, from
//! docs/protocol.md) ends the run with a diagnostic naming the fault, exit status 1, and a `stop`
//! sent wherever the connection still allows.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::thread::JoinHandle;
use std::time::Duration;

use apo::arm::remote::{RemoteArm, RemoteSettings};
use apo::arm::{Arm, ArmError};
use apo::exec::{self, ExecError, LoadedProgram, RunOptions};
use clap::Parser;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn box_corner() -> PathBuf {
    root().join("tests/exec_programs/box_corner.skill")
}

fn apo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("apo runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// `apo serve-sim` on an ephemeral port, killed when dropped.
struct SimServer {
    child: Child,
    address: String,
}

impl SimServer {
    fn start(args: &[&str]) -> SimServer {
        let mut child = Command::new(env!("CARGO_BIN_EXE_apo"))
            .arg("serve-sim")
            .args(args)
            .args(["--port", "0"])
            .current_dir(root())
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("serve-sim starts");
        let mut first = String::new();
        let stdout = child.stdout.take().expect("stdout");
        BufReader::new(stdout)
            .read_line(&mut first)
            .expect("reads the first line");
        let Some(address) = first.trim().strip_prefix("listening on ") else {
            let _ = child.kill();
            let mut stderr = String::new();
            if let Some(mut pipe) = child.stderr.take() {
                let _ = pipe.read_to_string(&mut stderr);
            }
            panic!("serve-sim did not start: {first:?} {stderr}");
        };
        SimServer {
            address: address.to_string(),
            child,
        }
    }

    fn arm(&self) -> String {
        format!("remote:{}", self.address)
    }
}

impl Drop for SimServer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A fresh directory for one test's files.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apo-remote-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// `apo run`/`apo replay` `args` on the in-process simulator and through `server`: the same
/// exit status, the same JSON (times and forces bit-identical: the simulator is deterministic
/// and numbers cross the wire exactly) and the same trace. Returns the JSON.
fn same_both_ways(server: &SimServer, args: &[&str], name: &str) -> serde_json::Value {
    let dir = scratch(&format!("{name}-traces"));
    let run = |arm: &str| {
        let trace = dir.join(format!("{}.csv", arm.replace(':', "_")));
        let mut all: Vec<&str> = args.to_vec();
        let trace_text = trace.display().to_string();
        // A generous deadline: the test machine may be loaded (the default is tested below).
        all.extend([
            "--json",
            "--arm",
            arm,
            "--trace",
            &trace_text,
            "--arm-timeout",
            "10000",
        ]);
        let out = apo(&all);
        let json: serde_json::Value = serde_json::from_str(&text(&out.stdout))
            .unwrap_or_else(|e| panic!("{e}: {} {}", text(&out.stdout), text(&out.stderr)));
        let trace = std::fs::read_to_string(&trace).expect("trace written");
        (out.status.code(), json, trace)
    };
    let (status, local, local_trace) = run("sim");
    let remote_arm = server.arm();
    let (remote_status, remote, remote_trace) = run(&remote_arm);
    assert_eq!(remote_status, status);
    for field in ["success", "final_state"] {
        assert_eq!(remote[field], local[field], "{field}");
    }
    let statements = local["statements"].as_array().expect("statements");
    assert!(!statements.is_empty());
    for (l, r) in statements
        .iter()
        .zip(remote["statements"].as_array().expect("statements"))
    {
        assert_eq!(r["statement"], l["statement"]);
        assert_eq!(r["outcome"], l["outcome"]);
    }
    assert_eq!(remote, local, "times, forces and the failure too");
    assert!(local_trace.lines().count() > 100, "a trace of every period");
    assert_eq!(remote_trace, local_trace);
    local
}

#[test]
fn the_real_recordings_program_runs_the_same_through_serve_sim() {
    let dir = scratch("real");
    let program = dir.join("program.skill");
    let demo = root().join("../shared/data/apo-viewer/peg_in_hole.pose.list");
    let cli = apo::cli::Cli::try_parse_from([
        "apo",
        "compile",
        demo.to_str().expect("utf-8"),
        "-o",
        program.to_str().expect("utf-8"),
        "--tolerance",
        "3",
    ])
    .expect("arguments");
    let compiled = apo::cli::run(cli).expect("compiles");
    assert_eq!(compiled.status, 0, "{}", compiled.stderr);
    let program = program.to_str().expect("utf-8");
    let server = SimServer::start(&[program, "--tolerance", "3"]);
    let json = same_both_ways(&server, &["run", program, "--tolerance", "3"], "real");
    assert_eq!(json["statements"][0]["statement"], "make_contact");
}

#[test]
fn the_box_corner_program_runs_the_same_through_serve_sim_perturbed_or_not() {
    let program = box_corner();
    let program = program.to_str().expect("utf-8");
    let server = SimServer::start(&[program]);
    let json = same_both_ways(&server, &["run", program], "box");
    assert_eq!(json["success"], true);
    assert_eq!(json["final_state"], "in_corner");
    // The perturbed start pose is sent in `start`; the sessions run one after another.
    for seed in ["1", "2"] {
        let args = ["run", program, "--perturb", "2mm,2deg", "--seed", seed];
        same_both_ways(&server, &args, &format!("box-{seed}"));
    }
}

#[test]
fn the_open_loop_replay_runs_the_same_through_serve_sim() {
    let scene = root().join("examples/box-corner/scene.toml");
    let scene = scene.to_str().expect("utf-8");
    let server = SimServer::start(&[scene]);
    same_both_ways(&server, &["replay", scene], "replay");
}

/// How the test arm misbehaves at its fifth `command`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Fault {
    /// Closes the connection instead of answering.
    Drop,
    /// Answers with a line that is not JSON.
    Garbage,
    /// Never answers.
    Stall,
    /// Answers with the next request's `seq`.
    OutOfOrder,
    /// Reports an error.
    Error,
    /// Welcomes in protocol 2.
    WrongProtocol,
    /// Refuses the start pose.
    RefuseStart,
}

/// What the test arm received: the `type` of every request, in order, until the client closed.
type Received = JoinHandle<Vec<String>>;

/// A test arm, written from docs/protocol.md: it holds the object still at the start pose (no
/// contact, zero wrench) and misbehaves as `fault` says. Serves one session.
fn test_arm(fault: Fault) -> (String, Received) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("binds");
    let address = listener.local_addr().expect("address").to_string();
    let handle = std::thread::spawn(move || {
        let (stream, _) = listener.accept().expect("a client");
        let mut writer = stream.try_clone().expect("clone");
        let mut received = Vec::new();
        let mut pose = String::from("[0,0,0,0,0,0,1]");
        let mut time = 0.0;
        let mut commands = 0;
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            let request: serde_json::Value = serde_json::from_str(&line).expect("JSON requests");
            let kind = request["type"].as_str().expect("a type").to_string();
            let seq = request["seq"].as_u64().expect("a seq");
            received.push(kind.clone());
            let measurement = |seq: u64, time: f64, pose: &str| {
                format!("{{\"type\":\"measurement\",\"seq\":{seq},\"time\":{time},\"pose\":{pose},\"wrench\":[0,0,0,0,0,0]}}\n")
            };
            let reply = match kind.as_str() {
                "hello" => {
                    let protocol = if fault == Fault::WrongProtocol { 2 } else { 1 };
                    format!("{{\"type\":\"welcome\",\"seq\":{seq},\"protocol\":{protocol},\"arm\":\"test arm\",\"period\":0.001,\"units\":{{\"length\":\"mm\",\"angle\":\"rad\",\"time\":\"s\",\"force\":\"N\",\"torque\":\"Nm\"}},\"frames\":{{\"pose\":\"held_in_environment\",\"axes\":\"environment\",\"torque_origin\":\"held\"}}}}\n")
                }
                "start" if fault == Fault::RefuseStart => format!(
                    "{{\"type\":\"error\",\"seq\":{seq},\"message\":\"the arm is 12.5 mm from the start pose; move it there first\"}}\n"
                ),
                "start" => {
                    pose = request["pose"].to_string();
                    measurement(seq, time, &pose)
                }
                "measure" => measurement(seq, time, &pose),
                "stop" => format!("{{\"type\":\"stopped\",\"seq\":{seq}}}\n"),
                "command" => {
                    commands += 1;
                    time += 0.001;
                    match fault {
                        _ if commands != 5 => measurement(seq, time, &pose),
                        Fault::Drop => break,
                        Fault::Garbage => "this is not JSON\n".to_string(),
                        Fault::Stall => continue,
                        Fault::OutOfOrder => measurement(seq + 1, time, &pose),
                        Fault::Error => format!("{{\"type\":\"error\",\"seq\":{seq},\"message\":\"joint 4 is at its torque limit\"}}\n"),
                        Fault::WrongProtocol | Fault::RefuseStart => unreachable!("no command after a failed set-up"),
                    }
                }
                other => panic!("an undocumented request `{other}`"),
            };
            // The client may already have closed its side.
            let _ = writer.write_all(reply.as_bytes());
        }
        received
    });
    (address, handle)
}

fn render(error: &dyn miette::Diagnostic, address: &str) -> String {
    let mut out = String::new();
    miette::GraphicalReportHandler::new_themed(miette::GraphicalTheme::unicode_nocolor())
        .with_width(400)
        .render_report(&mut out, error)
        .expect("renders");
    out.replace(address, "ADDR")
}

/// Only the stalling arm is ever waited for this long.
const TIMEOUT_MS: u64 = 500;

/// The box-corner program run through the library on a test arm with `fault`: the typed
/// error, and what the arm received.
fn run_on_test_arm(fault: Fault) -> (ArmError, String, Vec<String>) {
    let (address, received) = test_arm(fault);
    let mut loaded = LoadedProgram::load(&box_corner(), None).expect("loads");
    let start = loaded
        .start_pose(loaded.task(None).expect("task"))
        .expect("start");
    let settings = RemoteSettings {
        timeout: Some(Duration::from_millis(TIMEOUT_MS)),
        ..RemoteSettings::default()
    };
    let error = match RemoteArm::connect(&address, &settings) {
        Err(error) => error,
        Ok(mut arm) => match arm.start(Some(&start)) {
            Err(error) => error,
            Ok(_) => match exec::run(&mut loaded, &mut arm, &RunOptions::default()) {
                Err(ExecError::Arm(error)) => {
                    // The session is over: later calls give the same fault, without I/O.
                    assert_eq!(arm.measure(), Err(error.clone()));
                    error
                }
                other => panic!("expected an arm error, got {other:?}"),
            },
        },
    };
    let received = received.join().expect("the test arm ends");
    (error.clone(), render(&error, &address), received)
}

/// The same through the binary: exit status 1 and the diagnostic's code on stderr.
fn run_binary_on_test_arm(fault: Fault, code: &str) {
    let (address, received) = test_arm(fault);
    let arm = format!("remote:{address}");
    let timeout = TIMEOUT_MS.to_string();
    let program = box_corner();
    let out = apo(&[
        "run",
        program.to_str().expect("utf-8"),
        "--arm",
        &arm,
        "--arm-timeout",
        &timeout,
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains(code), "{code} not in {stderr}");
    assert!(stderr.contains("help:"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.stdout.is_empty());
    let received = received.join().expect("the test arm ends");
    if fault != Fault::Drop {
        assert_eq!(received.last().map(String::as_str), Some("stop"));
    }
}

/// Runs `fault` both ways; checks the stop and returns the library's error and its rendering.
fn fault_case(fault: Fault, code: &str) -> (ArmError, String) {
    let (error, rendered, received) = run_on_test_arm(fault);
    let setup = matches!(fault, Fault::WrongProtocol | Fault::RefuseStart);
    if !setup {
        // hello, start, measures, five commands, then the stop (the fault's end of the
        // session), nothing after it.
        assert_eq!(received[..2], ["hello", "start"]);
        let commands = received.iter().filter(|k| *k == "command").count();
        assert_eq!(commands, 5, "{received:?}");
    }
    match fault {
        Fault::Drop => {
            assert_eq!(received.last().map(String::as_str), Some("command"));
            assert!(rendered.contains("no `stop` can be sent"), "{rendered}");
        }
        _ => {
            assert_eq!(
                received.last().map(String::as_str),
                Some("stop"),
                "{received:?}"
            );
            assert!(rendered.contains("apo sent `stop`"), "{rendered}");
        }
    }
    assert!(rendered.contains(code), "{rendered}");
    run_binary_on_test_arm(fault, code);
    (error, rendered)
}

#[test]
fn a_connection_dropped_mid_motion_is_diagnosed() {
    let (error, rendered) = fault_case(Fault::Drop, "apo::arm::disconnected");
    assert!(matches!(error, ArmError::Disconnected { .. }));
    insta::assert_snapshot!("dropped", rendered);
}

#[test]
fn a_garbage_reply_is_diagnosed_and_the_arm_stopped() {
    let (error, rendered) = fault_case(Fault::Garbage, "apo::arm::malformed");
    assert!(matches!(error, ArmError::Malformed { .. }));
    insta::assert_snapshot!("garbage", rendered);
}

#[test]
fn a_reply_past_its_deadline_is_diagnosed_and_the_arm_stopped() {
    let (error, rendered) = fault_case(Fault::Stall, "apo::arm::timeout");
    assert!(matches!(
        error,
        ArmError::Timeout {
            timeout_ms: 500,
            ..
        }
    ));
    insta::assert_snapshot!("stalled", rendered);
}

#[test]
fn an_out_of_order_reply_is_diagnosed_and_the_arm_stopped() {
    let (error, rendered) = fault_case(Fault::OutOfOrder, "apo::arm::sequence");
    let ArmError::OutOfOrder { expected, got, .. } = error else {
        panic!("{error:?}");
    };
    assert_eq!(got, expected + 1);
    insta::assert_snapshot!("out_of_order", rendered);
}

#[test]
fn an_error_the_arm_reports_is_diagnosed_and_the_arm_stopped() {
    let (error, rendered) = fault_case(Fault::Error, "apo::arm::reported");
    assert!(matches!(error, ArmError::Reported { .. }));
    assert!(rendered.contains("joint 4 is at its torque limit"));
    insta::assert_snapshot!("reported", rendered);
}

#[test]
fn a_driver_speaking_another_protocol_is_refused() {
    let (error, rendered) = fault_case(Fault::WrongProtocol, "apo::arm::handshake");
    assert!(matches!(error, ArmError::Handshake { .. }));
    insta::assert_snapshot!("wrong_protocol", rendered);
}

#[test]
fn a_driver_refusing_the_start_pose_is_diagnosed() {
    let (error, rendered) = fault_case(Fault::RefuseStart, "apo::arm::reported");
    assert!(matches!(error, ArmError::Reported { .. }));
    assert!(rendered.contains("move it there first"));
    insta::assert_snapshot!("start_refused", rendered);
}

#[test]
fn a_refused_connection_is_diagnosed() {
    // A port that was just free: nothing listens on it.
    let address = {
        let listener = TcpListener::bind("127.0.0.1:0").expect("binds");
        listener.local_addr().expect("address").to_string()
    };
    let error = RemoteArm::connect(&address, &RemoteSettings::default()).expect_err("refused");
    assert!(matches!(error, ArmError::Connect { .. }));
    insta::assert_snapshot!("refused", render(&error, &address));
    let out = apo(&[
        "run",
        box_corner().to_str().expect("utf-8"),
        "--arm",
        &format!("remote:{address}"),
    ]);
    let stderr = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("apo::arm::connect"), "{stderr}");
    assert!(stderr.contains("apo serve-sim"), "{stderr}");
}

#[test]
fn the_default_deadline_is_ten_periods_and_at_least_100_ms() {
    let default = RemoteSettings::default();
    assert_eq!(default.reply_timeout(1e-3), Duration::from_millis(100));
    assert_eq!(default.reply_timeout(0.05), Duration::from_millis(500));
    let set = RemoteSettings {
        timeout: Some(Duration::from_millis(20)),
        ..default
    };
    assert_eq!(set.reply_timeout(0.05), Duration::from_millis(20));
}

#[test]
fn a_bad_arm_argument_is_a_usage_error() {
    for arm in [
        "robot",
        "remote:localhost",
        "remote::7070",
        "remote:host:port",
    ] {
        let out = apo(&["run", box_corner().to_str().expect("utf-8"), "--arm", arm]);
        assert_eq!(out.status.code(), Some(2), "{arm}");
        assert!(text(&out.stderr).contains("remote:HOST:PORT"), "{arm}");
    }
}

#[test]
fn serve_sim_answers_a_client_that_breaks_the_protocol_with_an_error() {
    let program = box_corner();
    let server = SimServer::start(&[program.to_str().expect("utf-8")]);
    let exchange = |lines: &[&str]| -> Vec<serde_json::Value> {
        let stream = TcpStream::connect(&server.address).expect("connects");
        let mut writer = stream.try_clone().expect("clone");
        for line in lines {
            writer
                .write_all(format!("{line}\n").as_bytes())
                .expect("sends");
        }
        BufReader::new(stream)
            .lines()
            .map(|l| serde_json::from_str(&l.expect("a line")).expect("JSON replies"))
            .collect()
    };
    // A command before the handshake, then garbage: an error each, and the session ends.
    let replies = exchange(&[r#"{"type":"measure","seq":0}"#]);
    assert_eq!(replies.len(), 1);
    assert_eq!(replies[0]["type"], "error");
    assert_eq!(replies[0]["message"], "`measure` before `hello`");
    let replies = exchange(&["{not json"]);
    assert_eq!(replies[0]["type"], "error");
    assert_eq!(replies[0]["seq"], serde_json::Value::Null);
    // A proper session: the start without a pose is the program's start state.
    let replies = exchange(&[
        r#"{"type":"hello","seq":0,"protocol":1,"client":"test"}"#,
        r#"{"type":"start","seq":1}"#,
        r#"{"type":"command","seq":2,"origin":[0,0,0],"linear_axes":[[1,0,0],[0,1,0],[0,0,1]],"linear":[{"velocity":10},{"velocity":0},{"velocity":0}],"angular_axes":[[1,0,0],[0,1,0],[0,0,1]],"angular":[{"velocity":0},{"velocity":0},{"velocity":0}],"precise":false}"#,
        r#"{"type":"stop","seq":3}"#,
        r#"{"type":"hello","seq":4,"protocol":1,"client":"test"}"#,
    ]);
    let kinds: Vec<&str> = replies
        .iter()
        .map(|r| r["type"].as_str().expect("type"))
        .collect();
    assert_eq!(
        kinds,
        ["welcome", "measurement", "measurement", "stopped", "error"]
    );
    assert_eq!(
        replies[1]["pose"],
        serde_json::json!([-30.0, -40.0, 60.0, 0.0, 0.0, 0.0, 1.0])
    );
    assert_eq!(replies[2]["seq"], 2);
    assert_eq!(replies[2]["pose"][0], -29.99);
    assert_eq!(replies[2]["time"], 0.001);
    assert_eq!(replies[2]["contacts"], 0);
}

#[test]
fn every_example_in_the_protocol_document_is_a_message_as_apo_sends_it() {
    let doc = std::fs::read_to_string(root().join("docs/protocol.md")).expect("docs/protocol.md");
    let mut in_block = false;
    let mut examples = 0;
    for line in doc.lines() {
        if line.starts_with("```") {
            in_block = line == "```jsonl";
            continue;
        }
        if !in_block || line.is_empty() {
            continue;
        }
        let written = if let Ok(request) = serde_json::from_str::<apo::arm::protocol::Request>(line)
        {
            apo::arm::protocol::line(&request)
        } else if let Ok(reply) = serde_json::from_str::<apo::arm::protocol::Reply>(line) {
            apo::arm::protocol::line(&reply)
        } else {
            panic!("not a message: {line}");
        };
        assert_eq!(written.trim_end(), line);
        examples += 1;
    }
    assert!(examples >= 10, "{examples} examples");
}
