//! `apo repl` as a program: scripted through a pipe (no prompts), and interactive in a real
//! terminal (tmux) with completion, multi-line input and the history file.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn box_corner() -> PathBuf {
    root().join("tests/exec_programs/box_corner.skill")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("apo-repl-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

#[test]
fn a_piped_session_prints_answers_without_prompts() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_apo"))
        .arg("repl")
        .arg(box_corner())
        .env("APO_HISTORY", "")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("apo runs");
    let script = "step\nstate\nmake_contact dir [1, 0,\n 0] -> against_wall\ncontinue\nstate\n";
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(script.as_bytes())
        .expect("script written");
    // The end of input ends the session.
    let output = child.wait_with_output().expect("apo ends");
    assert!(output.status.success(), "{output:?}");
    let stdout = String::from_utf8(output.stdout).expect("UTF-8");
    assert!(!stdout.contains("apo> "), "{stdout}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert!(lines[0].starts_with("loaded "), "{stdout}");
    assert_eq!(lines[1], "state `free` t(3,0,0) r(3,0,0) restricted(0,0)");
    assert!(
        lines[2].starts_with(" 1 make_contact     reached"),
        "{stdout}"
    );
    assert_eq!(
        lines[3],
        "state `on_floor` t(2,1,0) r(1,2,0) restricted(1,2)"
    );
    assert_eq!(lines[4], lines[3]);
    assert!(lines[5].starts_with("at the arm's pose: t(2,1,0) r(1,2,0)"));
    // The typed statement over two lines ran from `on_floor`.
    assert!(
        lines[6].starts_with(" * make_contact     reached"),
        "{stdout}"
    );
    assert!(lines[6].ends_with("-> against_wall"), "{stdout}");
    assert!(stdout.contains("the task is done: 3 statements ran, final state `in_corner`"));
    assert!(
        stdout.ends_with("restricted(3,3), 15 contacts\n"),
        "{stdout}"
    );
}

#[test]
fn an_unknown_arm_is_refused() {
    let output = Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(["repl", "--arm", "ur5"])
        .stdin(Stdio::null())
        .output()
        .expect("apo runs");
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("unknown arm `ur5`"));
}

/// A tmux server on a private socket, killed when dropped.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn command(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("tmux runs (CI installs it: .ci/run)")
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.command(&["capture-pane", "-p", "-t", "repl"]).stdout)
            .into_owned()
    }

    /// Types each of `keys`: a key name (`Tab`, `Enter`, `C-u`) is pressed, anything else typed
    /// literally.
    fn keys(&self, keys: &[&str]) {
        for key in keys {
            let named = ["Tab", "Enter", "C-u"].contains(key);
            let mut args = vec!["send-keys", "-t", "repl"];
            if !named {
                args.extend(["-l", "--"]);
            }
            args.push(key);
            let status = self.command(&args).status;
            assert!(status.success(), "send-keys {key:?}");
        }
    }

    /// Waits until the screen shows `text` (a deadline for waiting, not a timing assertion).
    fn wait_for(&self, text: &str) -> String {
        self.wait_until(text, |screen| screen.contains(text))
    }

    /// Waits until the last line with text on the screen (the prompt's line, whose trailing
    /// spaces tmux drops) is `line`.
    fn wait_for_prompt(&self, line: &str) -> String {
        self.wait_until(line, |screen| {
            screen.lines().rev().find(|l| !l.trim().is_empty()) == Some(line)
        })
    }

    fn wait_until(&self, what: &str, done: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let screen = self.screen();
            if done(&screen) {
                return screen;
            }
            assert!(
                Instant::now() < deadline,
                "the screen never showed {what:?}:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.command(&["kill-server"]);
    }
}

#[test]
fn the_interactive_repl_completes_edits_and_keeps_history() {
    let dir = scratch("tmux");
    let history = dir.join("history");
    let tmux = Tmux {
        socket: format!("apo-test-{}", std::process::id()),
    };
    let shell = format!(
        "APO_HISTORY='{}' '{}' repl '{}'",
        history.display(),
        env!("CARGO_BIN_EXE_apo"),
        box_corner().display()
    );
    let started = tmux.command(&[
        "new-session",
        "-d",
        "-x",
        "120",
        "-y",
        "40",
        "-s",
        "repl",
        &shell,
    ]);
    assert!(started.status.success(), "{started:?}");
    tmux.wait_for_prompt("apo>");

    // Two commands start with `con`: Tab completes the common part, a second Tab lists both.
    tmux.keys(&["con", "Tab", "Tab"]);
    let screen = tmux.wait_for("continue");
    assert!(screen.contains("contacts"), "{screen}");
    assert!(screen.contains("apo> cont"), "{screen}");
    tmux.keys(&["C-u"]);

    // A state name completes after `break`.
    tmux.keys(&["break in_c", "Tab"]);
    tmux.wait_for("apo> break in_corner");
    tmux.keys(&["Enter"]);
    tmux.wait_for("breakpoint at state `in_corner`");

    // An unfinished statement continues on the next line, after the continuation prompt.
    tmux.keys(&["make_contact dir [0, 0,", "Enter"]);
    tmux.wait_for_prompt("...");
    tmux.keys(&["-1] speed 10 mm/s -> on_f", "Tab"]);
    tmux.wait_for("...  -1] speed 10 mm/s -> on_floor");
    tmux.keys(&["Enter"]);
    tmux.wait_for(" * make_contact     reached");

    tmux.keys(&["state", "Enter"]);
    tmux.wait_for("at the arm's pose: t(2,1,0) r(1,2,0)");
    tmux.keys(&["quit", "Enter"]);

    // Leaving writes the history.
    let deadline = Instant::now() + Duration::from_secs(60);
    let written = loop {
        let text = std::fs::read_to_string(&history).unwrap_or_default();
        if text.contains("quit") {
            break text;
        }
        assert!(
            Instant::now() < deadline,
            "no history written to {}: {text:?}",
            history.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(written.contains("break in_corner"), "{written}");
    assert!(written.contains("state"), "{written}");
}
