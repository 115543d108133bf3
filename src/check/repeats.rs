//! Which calls of a task repeat an earlier one (written the same, as a task's cycles write
//! them): found once per task, so that the checks of names and types and the replay each skip
//! a repeat of a call they found clean.

use std::hash::Hasher;

use crate::lang::ast::*;

use super::names::NameHasher;
use super::types::{same_task_condition, same_task_value};

/// How many distinct calls a repeat is looked for among (the latest): enough for a cycle of a
/// few skills with a few argument values each, few enough that a call that repeats none costs
/// little more to check.
const REMEMBERED: usize = 16;

/// How many buckets the remembered calls' keys are counted in, by their top bits (which the
/// hash's last multiplication mixes best).
const KEY_BUCKETS: usize = 64;

/// The bucket of `key`.
fn bucket(key: u64) -> usize {
    (key >> (u64::BITS - KEY_BUCKETS.trailing_zeros())) as usize
}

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
        // How many of them have a key in each bucket: a call whose bucket holds none is new
        // without a search (most of a task whose calls all differ).
        let mut in_bucket = [0u8; KEY_BUCKETS];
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
            let found = if in_bucket[bucket(key)] == 0 {
                None
            } else {
                recent
                    .iter()
                    .find(|(seen_key, _, seen)| *seen_key == key && *seen == written)
                    .map(|(_, seen_index, _)| *seen_index)
            };
            earlier.push(found);
            if found.is_none() {
                in_bucket[bucket(key)] += 1;
                if recent.len() < REMEMBERED {
                    recent.push((key, index, written));
                } else {
                    in_bucket[bucket(recent[oldest].0)] -= 1;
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

/// The latest `N` things remembered, the oldest replaced first once there are `N`.
struct Latest<T, const N: usize> {
    recent: Vec<T>,
    oldest: usize,
}

impl<T, const N: usize> Latest<T, N> {
    fn new() -> Latest<T, N> {
        Latest {
            recent: Vec::new(),
            oldest: 0,
        }
    }

    fn iter(&self) -> std::slice::Iter<'_, T> {
        self.recent.iter()
    }

    fn insert(&mut self, item: T) {
        if self.recent.len() < N {
            self.recent.push(item);
        } else {
            self.recent[self.oldest] = item;
            self.oldest = (self.oldest + 1) % N;
        }
    }
}

/// The latest conditions of a task found clean by a check that reads nothing but the condition
/// and the task (its guards), by their text: a condition written the same is the same tree (as
/// a call is, for [`Repeats`]), and is not checked again.
pub struct CleanConditions<'t> {
    /// The text the conditions' spans point into.
    text: &'t str,
    recent: Latest<&'t str, REMEMBERED_CONDITIONS>,
}

impl<'t> CleanConditions<'t> {
    pub fn new(text: &'t str) -> CleanConditions<'t> {
        CleanConditions {
            text,
            recent: Latest::new(),
        }
    }

    fn written(&self, condition: &Condition) -> Option<&'t str> {
        written_in(self.text, condition)
    }

    /// Whether `condition` is written as one found clean.
    pub fn contains(&self, condition: &Condition) -> bool {
        self.written(condition)
            .is_some_and(|written| self.recent.iter().any(|clean| *clean == written))
    }

    /// Remembers `condition` as found clean, in place of the oldest when there are
    /// [`REMEMBERED_CONDITIONS`].
    pub fn insert(&mut self, condition: &Condition) {
        if let Some(written) = self.written(condition) {
            self.recent.insert(written);
        }
    }
}

/// How many clean calls [`CleanCalls`] remembers: a task's cycle takes turns among a few
/// skills, each with a few argument lists.
const REMEMBERED_CALLS: usize = 8;

/// The latest calls of a task found clean by the names-and-types check, which a call alike
/// (for [`same_task_call`]: the same but for numbers that agree in sign, zero and wholeness)
/// is not checked against again: the calls of a task differ mostly in speeds and distances,
/// which [`Repeats`] keeps apart.
pub struct CleanCalls<'p> {
    /// The text the calls' spans point into.
    text: &'p str,
    recent: Latest<&'p Call, REMEMBERED_CALLS>,
}

impl<'p> CleanCalls<'p> {
    pub fn new(text: &'p str) -> CleanCalls<'p> {
        CleanCalls {
            text,
            recent: Latest::new(),
        }
    }

    /// Whether `call` is alike to one found clean.
    pub fn contains(&self, call: &Call) -> bool {
        self.recent
            .iter()
            .any(|clean| same_task_call(clean, call, self.text))
    }

    /// Remembers `call` as found clean, in place of the oldest when there are
    /// [`REMEMBERED_CALLS`].
    pub fn insert(&mut self, call: &'p Call) {
        self.recent.insert(call);
    }
}

/// Whether a task's check of the calls `a` and `b` finds the same: the same skill, flag and
/// target, arguments of the same names in the same order with values alike
/// ([`same_task_value`]), and `until`s alike ([`same_task_condition`]) or written the same in
/// `text` (which their spans point into). Out of line: inlined in [`CleanCalls::contains`],
/// its search loaded every field of the call before the first compare, for each search.
#[inline(never)]
fn same_task_call(a: &Call, b: &Call, text: &str) -> bool {
    let same_name = |a: &Option<Name>, b: &Option<Name>| match (a, b) {
        (None, None) => true,
        (Some(a), Some(b)) => a.text == b.text,
        _ => false,
    };
    if a.name.text != b.name.text
        || !same_name(&a.target, &b.target)
        || !same_name(&a.flag, &b.flag)
    {
        return false;
    }
    // Each pool's range is read once (a read checks that the pool is filled).
    let (a_args, b_args): (&[Arg], &[Arg]) = (&a.args, &b.args);
    a_args.len() == b_args.len()
        && a_args
            .iter()
            .zip(b_args)
            .all(|(a, b)| a.name.text == b.name.text && same_task_value(&a.value, &b.value))
        && match (&a.until, &b.until) {
            (None, None) => true,
            // A condition written the same is the same tree: its text is compared first.
            (Some(a), Some(b)) => {
                written_in(text, a).is_some_and(|written_a| written_in(text, b) == Some(written_a))
                    || same_task_condition(a, b)
            }
            _ => false,
        }
}

/// The text of `condition` in `text`, which its span points into.
#[inline]
fn written_in<'t>(text: &'t str, condition: &Condition) -> Option<&'t str> {
    let span = condition.span();
    text.get(span.start..span.end)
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
