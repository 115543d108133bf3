//! The skills a document can call (its own and the stdlib's) with the file each is defined in
//! and its documentation comment.

use std::path::PathBuf;
use std::sync::OnceLock;

use crate::check::{stdlib, STDLIB_SOURCES};
use crate::lang::ast::{Program, SkillDecl};
use crate::lang::{parse, SourceFile};

use super::lookup::doc_comment;

/// A callable skill as the editor shows it.
pub struct SkillEntry<'a> {
    pub decl: &'a SkillDecl,
    /// `None` for a skill of the document itself.
    pub stdlib_file: Option<&'static StdlibFile>,
    pub doc: Option<String>,
}

/// One stdlib file: where an editor can open it, its text and its tree.
pub struct StdlibFile {
    /// The file in the source tree when it is there, else a copy of the embedded text written
    /// to the temporary directory (so that "go to definition" has a file to open).
    pub path: Option<PathBuf>,
    pub text: &'static str,
    pub program: Option<Program>,
}

/// The stdlib's files, parsed once.
pub fn stdlib_files() -> &'static [StdlibFile] {
    static FILES: OnceLock<Vec<StdlibFile>> = OnceLock::new();
    FILES.get_or_init(|| {
        STDLIB_SOURCES
            .iter()
            .map(|(name, text)| StdlibFile {
                path: stdlib_path(name, text),
                text,
                program: parse(&SourceFile::new(*name, *text)).ok(),
            })
            .collect()
    })
}

/// The stdlib file `name` (`stdlib/NAME.skill`) on disk: in the source tree, or written once.
fn stdlib_path(name: &str, text: &str) -> Option<PathBuf> {
    let in_tree = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(name);
    if std::fs::read_to_string(&in_tree).is_ok_and(|found| found == text) {
        return Some(in_tree);
    }
    let copy = std::env::temp_dir()
        .join(format!("apo-{}", env!("CARGO_PKG_VERSION")))
        .join(name);
    if std::fs::read_to_string(&copy).is_ok_and(|found| found == text) {
        return Some(copy);
    }
    std::fs::create_dir_all(copy.parent()?).ok()?;
    std::fs::write(&copy, text).ok()?;
    Some(copy)
}

/// The skill `name` as `program` can call it: the stdlib's (whose names a program cannot
/// take), else the program's own.
pub fn skill<'a>(program: Option<&'a Program>, name: &str) -> Option<SkillEntry<'a>> {
    if let Some(entry) = stdlib_skill(name) {
        return Some(entry);
    }
    if let Some(program) = program {
        if let Some(decl) = program.skills().find(|skill| skill.name.text == name) {
            return Some(SkillEntry {
                decl,
                stdlib_file: None,
                doc: doc_comment(program, decl.span),
            });
        }
    }
    None
}

fn stdlib_skill(name: &str) -> Option<SkillEntry<'static>> {
    stdlib_files().iter().find_map(|file| {
        let program = file.program.as_ref()?;
        let decl = program.skills().find(|skill| skill.name.text == name)?;
        Some(SkillEntry {
            decl,
            stdlib_file: Some(file),
            doc: doc_comment(program, decl.span),
        })
    })
}

/// Every skill `program` can call: the stdlib's, then its own.
pub fn skills(program: Option<&Program>) -> Vec<SkillEntry<'_>> {
    let mut out: Vec<SkillEntry> = stdlib()
        .skills
        .iter()
        .filter_map(|info| stdlib_skill(&info.name))
        .collect();
    for decl in program.into_iter().flat_map(|program| program.skills()) {
        if out
            .iter()
            .all(|entry| entry.decl.name.text != decl.name.text)
        {
            out.extend(skill(program, &decl.name.text));
        }
    }
    out
}
