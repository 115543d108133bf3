//! The REPL's commands: their names and help lines, and the parsing of one input line into a
//! command, or into a statement of the language to check and run.

/// Where `continue` stops.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Breakpoint {
    /// Before the task's statement with this number (from 1).
    Statement(usize),
    /// After a statement reaches this state.
    State(String),
}

/// What `break` does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BreakAction {
    List,
    Set(Breakpoint),
    Clear,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Command {
    Step,
    Continue,
    Break(BreakAction),
    Reset,
    List,
    State,
    Contacts,
    Dof,
    Wrench,
    Trace,
    Load(String),
    Help,
    Quit,
}

/// The commands with their arguments and what they do, in the order `help` lists them.
pub const COMMANDS: &[(&str, &str, &str)] = &[
    (
        "step",
        "",
        "run the next statement; print its outcome and the state reached",
    ),
    (
        "continue",
        "",
        "run statements until a breakpoint or the end of the task",
    ),
    (
        "break",
        "[N | STATE | clear]",
        "stop before statement N, or after reaching STATE; no argument lists them",
    ),
    (
        "reset",
        "",
        "put the arm back at the task's start and start the task again",
    ),
    (
        "list",
        "",
        "the task's statements; `>` marks the next one, `*` a breakpoint",
    ),
    (
        "state",
        "",
        "the current state's name and DOF indices, and the indices at the arm's pose",
    ),
    (
        "contacts",
        "",
        "the contacts at the arm's pose: kind, features, gap",
    ),
    (
        "dof",
        "",
        "the DOF indices at the arm's pose, component by component",
    ),
    (
        "wrench",
        "",
        "the measured contact force (N) and torque (N·m)",
    ),
    (
        "trace",
        "",
        "the statements run so far (`*`: typed at the prompt)",
    ),
    (
        "load",
        "PROGRAM",
        "load a program (checked) and start its first task",
    ),
    ("help", "", "this list"),
    ("quit", "", "leave (also `exit`, or end of input)"),
];

/// One input line, classified.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Parsed {
    Empty,
    Command(Command),
    /// A command word with wrong arguments: the message says what is expected.
    Usage(String),
    /// Not a command: a statement of the language (or an error the checker will report).
    Statement,
}

/// Classifies a line by its first word: a command word makes it a command.
pub fn parse(line: &str) -> Parsed {
    let mut words = line.split_whitespace();
    let Some(first) = words.next() else {
        return Parsed::Empty;
    };
    let rest: Vec<&str> = words.collect();
    let bare = |command: Command, name: &str| {
        if rest.is_empty() {
            Parsed::Command(command)
        } else {
            Parsed::Usage(format!("`{name}` takes no argument"))
        }
    };
    match first {
        "step" => bare(Command::Step, first),
        "continue" => bare(Command::Continue, first),
        "reset" => bare(Command::Reset, first),
        "list" => bare(Command::List, first),
        "state" => bare(Command::State, first),
        "contacts" => bare(Command::Contacts, first),
        "dof" => bare(Command::Dof, first),
        "wrench" => bare(Command::Wrench, first),
        "trace" => bare(Command::Trace, first),
        "help" => bare(Command::Help, first),
        "quit" | "exit" => bare(Command::Quit, first),
        "break" => match rest.as_slice() {
            [] => Parsed::Command(Command::Break(BreakAction::List)),
            ["clear"] => Parsed::Command(Command::Break(BreakAction::Clear)),
            [target] => match target.parse::<usize>() {
                Ok(0) => Parsed::Usage("statements are numbered from 1".to_string()),
                Ok(number) => Parsed::Command(Command::Break(BreakAction::Set(
                    Breakpoint::Statement(number),
                ))),
                Err(_) => Parsed::Command(Command::Break(BreakAction::Set(Breakpoint::State(
                    target.to_string(),
                )))),
            },
            _ => Parsed::Usage("write `break N`, `break STATE` or `break clear`".to_string()),
        },
        "load" => {
            // The path is the rest of the line, so that it may contain spaces.
            let path = line.trim_start()["load".len()..].trim();
            if path.is_empty() {
                Parsed::Usage("write `load PROGRAM` (a `.skill` file)".to_string())
            } else {
                Parsed::Command(Command::Load(path.to_string()))
            }
        }
        _ => Parsed::Statement,
    }
}

/// The `help` text.
pub fn help() -> String {
    let mut out = String::from("commands:\n");
    for (name, args, what) in COMMANDS {
        let usage = if args.is_empty() {
            name.to_string()
        } else {
            format!("{name} {args}")
        };
        out.push_str(&format!("  {usage:<26} {what}\n"));
    }
    out.push_str(
        "any other line is a statement of the language (e.g. `make_contact dir [0, 0, -1] -> s1`):\n\
         it is checked from the current state and run at once; an unfinished statement continues\n\
         on the next line (an empty line ends it)\n",
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_and_statements() {
        assert_eq!(parse("  step "), Parsed::Command(Command::Step));
        assert_eq!(parse(""), Parsed::Empty);
        assert_eq!(parse("exit"), Parsed::Command(Command::Quit));
        assert_eq!(
            parse("break 3"),
            Parsed::Command(Command::Break(BreakAction::Set(Breakpoint::Statement(3))))
        );
        assert_eq!(
            parse("break seated"),
            Parsed::Command(Command::Break(BreakAction::Set(Breakpoint::State(
                "seated".into()
            ))))
        );
        assert_eq!(
            parse("break"),
            Parsed::Command(Command::Break(BreakAction::List))
        );
        assert!(matches!(parse("break 0"), Parsed::Usage(_)));
        assert!(matches!(parse("break a b"), Parsed::Usage(_)));
        assert!(matches!(parse("step 2"), Parsed::Usage(_)));
        assert!(matches!(parse("load"), Parsed::Usage(_)));
        assert_eq!(
            parse("load my dir/p.skill"),
            Parsed::Command(Command::Load("my dir/p.skill".into()))
        );
        assert_eq!(parse("make_contact dir [0, 0, -1]"), Parsed::Statement);
    }

    #[test]
    fn help_lists_every_command() {
        let text = help();
        for (name, _, _) in COMMANDS {
            assert!(text.contains(name), "{name}");
        }
    }
}
