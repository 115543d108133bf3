//! Which calls of a task repeat an earlier one (written the same, as a task's cycles write
//! them): found once per task, so that the checks of names and types and the replay each skip
//! a repeat of a call they found clean.

use std::hash::Hasher;

use crate::lang::ast::*;

use super::names::NameHasher;

/// How many distinct calls a repeat is looked for among (the latest): enough for a cycle of a
/// few skills with a few argument values each, few enough that a call that repeats none costs
/// little more to check.
const REMEMBERED: usize = 16;

/// For each statement of a task's body, in order, the earlier statement it repeats (the first
/// of its kind, which repeats none), if any.
#[derive(Debug, Default)]
pub struct Repeats {
    earlier: Vec<Option<usize>>,
}

impl Repeats {
    /// The repeats among `task`'s calls; `text` is the source its spans point into.
    pub fn of_task(task: &TaskDecl, text: &str) -> Repeats {
        // The latest distinct calls: (key, statement index, text), the oldest replaced
        // first once there are `REMEMBERED`.
        let mut recent: Vec<(u64, usize, &str)> = Vec::new();
        let mut oldest = 0;
        let mut earlier = Vec::with_capacity(task.body.lines.len());
        for (index, statement) in task_statements(task).enumerate() {
            // A call's tree is its text's (with the spans moved): the same text is the same
            // call, found by one comparison of bytes after one of keys.
            let (Statement::Call(call), Some(written)) = (
                statement,
                text.get(statement.span().start..statement.span().end),
            ) else {
                earlier.push(None);
                continue;
            };
            let key = call_key(call, written);
            let found = recent
                .iter()
                .find(|(seen_key, _, seen)| *seen_key == key && *seen == written)
                .map(|(_, seen_index, _)| *seen_index);
            earlier.push(found);
            if found.is_none() {
                if recent.len() < REMEMBERED {
                    recent.push((key, index, written));
                } else {
                    recent[oldest] = (key, index, written);
                    oldest = (oldest + 1) % REMEMBERED;
                }
            }
        }
        Repeats { earlier }
    }

    /// How many statements the task has.
    pub fn statements(&self) -> usize {
        self.earlier.len()
    }

    /// The earlier statement that `statement` (an index into the task's statements) repeats.
    pub fn earlier(&self, statement: usize) -> Option<usize> {
        self.earlier.get(statement).copied().flatten()
    }
}

/// How many clean conditions [`CleanConditions`] remembers: a task's calls write a few.
const REMEMBERED_CONDITIONS: usize = 4;

/// The latest conditions of a task found clean by a check that reads nothing but the condition
/// and the task (its guards), by their text: a condition written the same is the same tree (as
/// a call is, for [`Repeats`]), and is not checked again.
pub struct CleanConditions<'t> {
    /// The text the conditions' spans point into.
    text: &'t str,
    recent: Vec<&'t str>,
    oldest: usize,
}

impl<'t> CleanConditions<'t> {
    pub fn new(text: &'t str) -> CleanConditions<'t> {
        CleanConditions {
            text,
            recent: Vec::new(),
            oldest: 0,
        }
    }

    fn written(&self, condition: &Condition) -> Option<&'t str> {
        let span = condition.span();
        self.text.get(span.start..span.end)
    }

    /// Whether `condition` is written as one found clean.
    pub fn contains(&self, condition: &Condition) -> bool {
        self.written(condition)
            .is_some_and(|written| self.recent.contains(&written))
    }

    /// Remembers `condition` as found clean, in place of the oldest when there are
    /// [`REMEMBERED_CONDITIONS`].
    pub fn insert(&mut self, condition: &Condition) {
        let Some(written) = self.written(condition) else {
            return;
        };
        if self.recent.len() < REMEMBERED_CONDITIONS {
            self.recent.push(written);
        } else {
            self.recent[self.oldest] = written;
            self.oldest = (self.oldest + 1) % REMEMBERED_CONDITIONS;
        }
    }
}

/// Whether `condition` names a parameter anywhere (which a call's binding resolves, so that
/// its checks read more than the condition).
pub fn names_parameter(condition: &Condition) -> bool {
    let expr_names = |expr: &Expr| match expr {
        Expr::Ref(_) => true,
        Expr::Condition(inner) => names_parameter(inner),
        Expr::Vector(_) | Expr::Quantity(_) | Expr::Text(_) => false,
    };
    match condition {
        Condition::Compare(comparison) => {
            let direction = match &comparison.measure {
                Measure::Force { along: Some(e), .. } | Measure::Torque { about: Some(e), .. } => {
                    expr_names(e)
                }
                _ => false,
            };
            direction || expr_names(&comparison.value)
        }
        Condition::Ref(_) => true,
        Condition::Not(inner, _) => names_parameter(inner),
        Condition::And(operands, _) | Condition::Or(operands, _) => {
            operands.iter().any(names_parameter)
        }
    }
}

/// A hash of a call's text (the name tables' hash), with the lengths of its name and argument
/// list and whether it has a target (which guard against a text its spans do not point into).
fn call_key(call: &Call, text: &str) -> u64 {
    let mut hasher = NameHasher::default();
    hasher.write_usize(
        call.name.text.len() | call.args.len() << 8 | usize::from(call.target.is_some()) << 16,
    );
    hasher.write(text.as_bytes());
    hasher.finish()
}

/// The statements of a task's body (not those of its `recover` and `on error` blocks), in order:
/// what [`Repeats`] indexes.
fn task_statements(task: &TaskDecl) -> impl Iterator<Item = &Statement> {
    task.body.items().filter_map(|item| match item {
        TaskItem::Statement(statement) => Some(statement),
        _ => None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lang::{parse, SourceFile};

    #[test]
    fn a_call_repeats_the_first_earlier_call_written_the_same() {
        let text = "task t from s {\n  a x 1 -> s\n  guard force > 1 N => abort \"f\"\n  b x 1\n  a  x 1  -> s\n  abort \"stop\"\n  b x 2\n  b x 1\n  a x 1 -> s\n}\n";
        let program = parse(&SourceFile::new("t.skill", text)).unwrap();
        let repeats = Repeats::of_task(program.tasks().next().unwrap(), text);
        let found: Vec<Option<usize>> = (0..7).map(|index| repeats.earlier(index)).collect();
        assert_eq!(found, [None, None, None, None, None, Some(1), Some(0)]);
    }

    #[test]
    fn a_repeat_is_looked_for_among_the_latest_distinct_calls() {
        let mut text = String::from("task t from s {\n");
        for value in 0..=REMEMBERED {
            text.push_str(&format!("  a x {value}\n"));
        }
        text.push_str("  a x 0\n  a x 2\n}\n");
        let program = parse(&SourceFile::new("t.skill", text.as_str())).unwrap();
        let repeats = Repeats::of_task(program.tasks().next().unwrap(), &text);
        // The first call was replaced by the seventeenth, the second by the first's repeat.
        assert_eq!(repeats.earlier(REMEMBERED + 1), None);
        assert_eq!(repeats.earlier(REMEMBERED + 2), Some(2));
    }
}
