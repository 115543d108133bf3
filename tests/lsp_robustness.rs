//! `apo lsp` against bad input: malformed frames and requests, unknown files, a program outside
//! any scene, a scene that fails to load; and random edit sequences on the shipped programs,
//! after which the server is still running and its diagnostics are `apo check`'s.

#[path = "lsp/client.rs"]
mod client;
#[path = "lsp/expected.rs"]
mod expected;

use std::path::{Path, PathBuf};

use client::{uri, Client};
use proptest::prelude::*;
use serde_json::{json, Value};

fn code_of(answer: &Value) -> i64 {
    answer["error"]["code"]
        .as_i64()
        .unwrap_or_else(|| panic!("expected an error: {answer}"))
}

#[test]
fn malformed_messages_get_an_error_and_the_server_goes_on() {
    let mut client = Client::start();
    // Not JSON at all: logged, and the next request is answered.
    client.send_raw(b"Content-Length: 9\r\n\r\n{not json");
    let logged = client.wait_for(|message| message["method"] == "window/logMessage");
    assert!(
        logged["params"]["message"]
            .as_str()
            .unwrap()
            .contains("cannot read"),
        "{logged}"
    );
    // A request with parameters of the wrong shape.
    let answer = client.request("textDocument/hover", json!({"textDocument": 3}));
    assert_eq!(code_of(&answer), -32602, "{answer}");
    // A method the server does not know.
    let answer = client.request("textDocument/rename", json!({}));
    assert_eq!(code_of(&answer), -32601, "{answer}");
    // A document that is neither open nor a file.
    let answer = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": "untitled:nowhere"}, "position": {"line": 0, "character": 0}}),
    );
    assert_eq!(code_of(&answer), -32602, "{answer}");
    // A file that does not exist.
    let answer = client.request(
        "textDocument/definition",
        json!({"textDocument": {"uri": "file:///no/such/program.skill"},
               "position": {"line": 0, "character": 0}}),
    );
    assert_eq!(code_of(&answer), -32602);
    assert!(answer["error"]["message"]
        .as_str()
        .unwrap()
        .contains("cannot read"));
    // A change to a document that is not open is logged.
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": "file:///not/open.skill", "version": 2},
               "contentChanges": [{"text": "x"}]}),
    );
    let logged = client.wait_for(|message| message["method"] == "window/logMessage");
    assert!(logged["params"]["message"]
        .as_str()
        .unwrap()
        .contains("not open"));
    // Positions past the end of the text and a program that does not parse.
    let diagnostics = client.open("untitled:broken", "state s = pose [1, 2] mm\n");
    assert_eq!(diagnostics[0]["code"], "apo::parse::syntax");
    let answer = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": "untitled:broken"}, "position": {"line": 99, "character": 99}}),
    );
    assert_eq!(answer["result"], Value::Null, "{answer}");
    let answer = client.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": "untitled:broken"}, "options": {"tabSize": 2, "insertSpaces": true}}),
    );
    assert!(answer["error"]["message"]
        .as_str()
        .unwrap()
        .contains("does not parse"));
    assert!(client.is_running());
    client.shutdown();
}

#[test]
fn programs_without_a_usable_scene_get_diagnostics() {
    let mut client = Client::start();
    // No scene at all (an unsaved buffer).
    let diagnostics = client.open(
        "untitled:loose",
        "hold peg in hole\nstate s = pose [0, 0, 0] mm\n",
    );
    let messages: Vec<&str> = diagnostics
        .iter()
        .map(|d| d["message"].as_str().unwrap())
        .collect();
    assert!(
        messages
            .iter()
            .any(|m| m.starts_with("the program names no scene")),
        "{messages:?}"
    );

    // A scene file that does not exist.
    let dir = std::env::temp_dir().join(format!("apo-lsp-scenes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let program = "scene \"missing.toml\"\nhold peg in hole\nstate s = pose [0, 0, 0] mm\ntask t from s {\n}\n";
    let path = dir.join("missing.skill");
    let diagnostics = client.open(&uri_in(&path), program);
    expected::assert_same(&diagnostics, &path, program);
    assert_eq!(diagnostics[0]["code"], "apo::check::scene");

    // A scene that reads but whose geometry fails to load (its model is not there).
    std::fs::write(
        dir.join("broken.toml"),
        "units = \"mm\"\nheld = \"peg\"\nenvironment = \"hole\"\n\
         [objects.peg]\nmodel = \"peg.obj\"\npose = [0, 0, 0, 0, 0, 0, 1]\n\
         [objects.hole]\nmodel = \"hole.obj\"\npose = [0, 0, 0, 0, 0, 0, 1]\n",
    )
    .unwrap();
    let program = program.replace("missing.toml", "broken.toml");
    let path = dir.join("broken.skill");
    let diagnostics = client.open(&uri_in(&path), &program);
    expected::assert_same(&diagnostics, &path, &program);
    assert!(
        diagnostics
            .iter()
            .any(|d| d["code"] == "apo::check::replay"),
        "{diagnostics:?}"
    );
    // Hover on its state says why no indices are known.
    let answer = client.request(
        "textDocument/hover",
        json!({"textDocument": {"uri": uri_in(&path)}, "position": {"line": 2, "character": 6}}),
    );
    let hover = answer["result"]["contents"]["value"].as_str().unwrap();
    assert!(hover.contains("DOF indices unknown"), "{hover}");
    client.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}

/// A file URI for a path that may not exist yet.
fn uri_in(path: &Path) -> String {
    format!("file://{}", path.display())
}

/// The shipped programs the edits start from, with their texts.
fn shipped() -> Vec<(PathBuf, String)> {
    let mut paths = vec![
        PathBuf::from("examples/peg_in_hole.skill"),
        PathBuf::from("examples/user_skill.skill"),
    ];
    for dir in [
        "examples/t-slot",
        "examples/box-corner",
        "examples/square-peg",
    ] {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "skill") {
                paths.push(path);
            }
        }
    }
    paths.sort();
    paths
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).unwrap();
            (path, text)
        })
        .collect()
}

/// One edit: replace `length` bytes at `at` (fractions of the text) by an insertion, nothing,
/// or a piece of another shipped program.
#[derive(Debug, Clone)]
enum Edit {
    Insert {
        at: f64,
        text: String,
    },
    Delete {
        at: f64,
        length: usize,
    },
    Paste {
        at: f64,
        from: usize,
        start: f64,
        length: usize,
    },
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (0.0..1.0, "[a-z_ \\[\\],0-9.\n{}>#\"-]{0,12}")
            .prop_map(|(at, text)| Edit::Insert { at, text }),
        (0.0..1.0, 0usize..40).prop_map(|(at, length)| Edit::Delete { at, length }),
        (0.0..1.0, 0usize..8, 0.0..1.0, 0usize..200).prop_map(|(at, from, start, length)| {
            Edit::Paste {
                at,
                from,
                start,
                length,
            }
        }),
    ]
}

fn boundary(text: &str, fraction: f64) -> usize {
    let mut offset = ((text.len() as f64) * fraction) as usize;
    offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    offset
}

/// Applies an edit to `text`; returns the range replaced (byte offsets) and the new text.
fn apply(text: &str, edit: &Edit, programs: &[(PathBuf, String)]) -> (usize, usize, String) {
    match edit {
        Edit::Insert { at, text: inserted } => {
            let at = boundary(text, *at);
            (at, at, inserted.clone())
        }
        Edit::Delete { at, length } => {
            let start = boundary(text, *at);
            let end = boundary(
                text,
                ((start + length) as f64 / text.len().max(1) as f64).min(1.0),
            );
            (start, end.max(start), String::new())
        }
        Edit::Paste {
            at,
            from,
            start,
            length,
        } => {
            let source = &programs[from % programs.len()].1;
            let begin = boundary(source, *start);
            let end = boundary(
                source,
                ((begin + length) as f64 / source.len() as f64).min(1.0),
            );
            let at = boundary(text, *at);
            (at, at, source[begin..end.max(begin)].to_string())
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Random edit sequences sent as incremental changes: the server keeps running, and its
    /// final diagnostics are `apo check`'s on the final text.
    #[test]
    fn random_edits_never_crash_and_end_with_apo_checks_diagnostics(
        start in 0usize..8,
        edits in prop::collection::vec(edit(), 1..12),
    ) {
        let programs = shipped();
        let (path, original) = &programs[start % programs.len()];
        let mut client = Client::start();
        let uri = uri(path);
        client.open(&uri, original);
        let mut text = original.clone();
        let mut last = Vec::new();
        for (version, edit) in edits.iter().enumerate() {
            let (start, end, inserted) = apply(&text, edit, &programs);
            client.notify(
                "textDocument/didChange",
                json!({"textDocument": {"uri": uri, "version": version + 2},
                       "contentChanges": [{"range": expected::range(&text, start, end), "text": inserted}]}),
            );
            text.replace_range(start..end, &inserted);
            last = client.diagnostics(&uri);
            // Every request on the edited text is answered.
            let position = expected::position(&text, boundary(&text, 0.5));
            for method in ["textDocument/hover", "textDocument/definition", "textDocument/completion"] {
                let answer = client.request(method, json!({"textDocument": {"uri": uri}, "position": position}));
                prop_assert!(answer.get("result").is_some(), "{method}: {answer}");
            }
        }
        prop_assert!(client.is_running());
        expected::assert_same(&last, path, &text);
        client.shutdown();
    }
}
