//! `apo repl [PROGRAM]`: the REPL session ([`crate::repl`]) on a terminal, with line editing,
//! history and completion (rustyline), or fed line by line from a pipe. This is the one command
//! that does its own I/O: it reads until `quit` or the end of input.
//!
//! - Terminal: prompt `apo> `, `...  ` while a statement is unfinished; Tab completes commands,
//!   keywords, skill, parameter and state names, and paths after `load`; Ctrl-C drops the
//!   unfinished statement, Ctrl-D leaves. History is kept in [`history_path`]; failing to read
//!   or write it is not an error.
//! - Not a terminal (a script, a test): no prompt, no echo, no history; each line's answer is
//!   written to standard output as soon as it is computed; the end of input ends an
//!   unfinished statement (as an empty line does) and the session.

use std::io::{BufRead, IsTerminal, Write};
use std::path::{Path, PathBuf};

use rustyline::completion::{Completer, FilenameCompleter, Pair};
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::history::FileHistory;
use rustyline::validate::Validator;
use rustyline::{CompletionType, Config, Context, Editor, Helper};

use super::Output;
use crate::repl::completion::{self, Vocabulary};
use crate::repl::{Session, SessionOptions};

const PROMPT: &str = "apo> ";
const CONTINUATION: &str = "...  ";

/// Where the history is kept: `$APO_HISTORY` (empty: no history), else
/// `$XDG_STATE_HOME/apo/history`, else `~/.local/state/apo/history`.
pub fn history_path() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("APO_HISTORY") {
        return (!path.is_empty()).then(|| PathBuf::from(path));
    }
    let state = std::env::var_os("XDG_STATE_HOME")
        .filter(|dir| !dir.is_empty())
        .map(PathBuf::from)
        .or_else(|| {
            std::env::var_os("HOME")
                .filter(|dir| !dir.is_empty())
                .map(|home| PathBuf::from(home).join(".local/state"))
        })?;
    Some(state.join("apo/history"))
}

/// `apo repl [PROGRAM] --arm ARM`.
pub fn run(program: Option<&Path>, arm: &str, tolerance: Option<f64>) -> Output {
    match super::run::check_arm(arm) {
        Ok(super::run::ArmChoice::Sim) => {}
        Ok(super::run::ArmChoice::Remote(_)) => {
            return Output {
                stdout: String::new(),
                stderr: format!(
                    "error: the REPL steps the in-process simulator only, not `{arm}`
  help: use `--arm sim`, or `apo run … --arm {arm}` to run a whole task on a remote arm
"
                ),
                status: 2,
            }
        }
        Err(output) => return output,
    }
    let mut session = Session::new(SessionOptions { tolerance });
    let stdout = std::io::stdout();
    if let Some(program) = program {
        print(&stdout, &session.load(program));
    }
    if std::io::stdin().is_terminal() {
        if let Some(status) = interactive(&mut session) {
            return status;
        }
    }
    piped(&mut session);
    Output::success(String::new())
}

fn print(stdout: &std::io::Stdout, text: &str) {
    let mut out = stdout.lock();
    // A closed standard output ends nothing here: the session goes on reading.
    let _ = out.write_all(text.as_bytes());
    let _ = out.flush();
}

/// Reads standard input line by line, without prompts.
fn piped(session: &mut Session) {
    let stdout = std::io::stdout();
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { break };
        let reply = session.feed(&line);
        print(&stdout, &reply.text);
        if reply.quit {
            return;
        }
    }
    if session.is_pending() {
        print(&stdout, &session.feed("").text);
    }
}

/// The terminal session; `None` when the line editor cannot start (then input is piped).
fn interactive(session: &mut Session) -> Option<Output> {
    let config = Config::builder()
        .completion_type(CompletionType::List)
        .auto_add_history(true)
        .build();
    let mut editor: Editor<ReplHelper, FileHistory> = Editor::with_config(config).ok()?;
    editor.set_helper(Some(ReplHelper {
        vocabulary: session.vocabulary(),
        files: FilenameCompleter::new(),
    }));
    let history = history_path();
    if let Some(path) = &history {
        let _ = editor.load_history(path);
    }
    let stdout = std::io::stdout();
    loop {
        let prompt = if session.is_pending() {
            CONTINUATION
        } else {
            PROMPT
        };
        match editor.readline(prompt) {
            Ok(line) => {
                let reply = session.feed(&line);
                print(&stdout, &reply.text);
                if reply.quit {
                    break;
                }
                if let Some(helper) = editor.helper_mut() {
                    helper.vocabulary = session.vocabulary();
                }
            }
            Err(ReadlineError::Interrupted) => session.cancel(),
            Err(ReadlineError::Eof) => break,
            Err(error) => {
                print(
                    &stdout,
                    &format!("error: cannot read the terminal: {error}\n"),
                );
                break;
            }
        }
    }
    if let Some(path) = &history {
        if let Some(dir) = path.parent() {
            let _ = std::fs::create_dir_all(dir);
        }
        let _ = editor.save_history(path);
    }
    Some(Output::success(String::new()))
}

/// Completion for the line editor: the session's vocabulary, and paths after `load`.
struct ReplHelper {
    vocabulary: Vocabulary,
    files: FilenameCompleter,
}

impl Completer for ReplHelper {
    type Candidate = Pair;

    fn complete(
        &self,
        line: &str,
        pos: usize,
        ctx: &Context<'_>,
    ) -> rustyline::Result<(usize, Vec<Pair>)> {
        if line.trim_start().starts_with("load ") {
            return self.files.complete(line, pos, ctx);
        }
        let (start, words) = completion::complete(line, pos, &self.vocabulary);
        Ok((
            start,
            words
                .into_iter()
                .map(|word| Pair {
                    display: word.clone(),
                    replacement: word,
                })
                .collect(),
        ))
    }
}

impl Hinter for ReplHelper {
    type Hint = String;
}

impl Highlighter for ReplHelper {}

impl Validator for ReplHelper {}

impl Helper for ReplHelper {}
