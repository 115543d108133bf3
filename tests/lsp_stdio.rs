//! `apo lsp` driven over stdio as an editor drives it, on the shipped peg-in-hole program (the
//! real recording's geometry) and on a broken copy of it: initialize, didOpen, didChange,
//! hover, definition, references, completion, formatting, symbols, inlay hints, shutdown.

#[path = "lsp/client.rs"]
mod client;
#[path = "lsp/expected.rs"]
mod expected;

use std::path::{Path, PathBuf};

use client::{uri, Client};
use serde_json::{json, Value};

fn example() -> (PathBuf, String) {
    let path = PathBuf::from("examples/peg_in_hole.skill");
    let text = std::fs::read_to_string(&path).unwrap();
    (path, text)
}

/// The position of the first `needle` in `text`, `shift` characters in.
fn at(text: &str, needle: &str, shift: usize) -> Value {
    let offset = text.find(needle).unwrap_or_else(|| panic!("no {needle:?}"));
    expected::position(text, offset + shift)
}

fn text_position(uri: &str, position: Value) -> Value {
    json!({"textDocument": {"uri": uri}, "position": position})
}

/// The broken copy: the first `make_contact` points away from the tower it should touch, and
/// a statement expects a state that does not exist.
fn broken(text: &str) -> String {
    let broken = text
        .replacen(
            "make_contact dir [-0.3, -0.954, 0]",
            "make_contact dir [0.3, 0.954, 0]",
            1,
        )
        .replacen("-> edge_on_bottom", "-> edge_on_botom", 1);
    assert_ne!(broken, text);
    broken
}

fn hover_text(client: &mut Client, uri: &str, position: Value) -> String {
    let answer = client.request("textDocument/hover", text_position(uri, position));
    answer["result"]["contents"]["value"]
        .as_str()
        .unwrap_or_else(|| panic!("no hover: {answer}"))
        .to_string()
}

#[test]
fn an_editor_session_on_the_peg_in_hole_program() {
    let (path, text) = example();
    let uri = uri(&path);
    let mut client = Client::start();

    // The shipped program: the diagnostics are apo check's (none).
    let diagnostics = client.open(&uri, &text);
    expected::assert_same(&diagnostics, &path, &text);

    // A hover on a state shows its pose, indices and contacts.
    let hover = hover_text(&mut client, &uri, at(&text, "state corner_on_tower", 8));
    assert!(hover.contains("**state `corner_on_tower`**"), "{hover}");
    assert!(hover.contains("pose [57.106, 71.418, 0.723] mm"), "{hover}");
    assert!(hover.contains("`t(2,1,0) r(2,1,0)`"), "{hover}");
    assert!(
        hover.contains("VF (held vertex on a face)") || hover.contains("EE"),
        "{hover}"
    );
    assert!(hover.contains(" mm |"), "gap column: {hover}");

    // A hover on a statement: signature, contracts, the DOF transition.
    let hover = hover_text(&mut client, &uri, at(&text, "make_contact dir [-0.3", 3));
    assert!(
        hover.contains("skill make_contact(dir: direction"),
        "{hover}"
    );
    assert!(hover.contains("requires maintaining(dir)"), "{hover}");
    assert!(
        hover.contains("`above_tower` `t(3,0,0) r(3,0,0)` → `corner_on_tower` `t(2,1,0) r(2,1,0)`"),
        "{hover}"
    );

    // A hover on a quantity: its unit and dimension.
    let hover = hover_text(&mut client, &uri, at(&text, "30 N", 0));
    assert!(hover.contains("a force in N"), "{hover}");
    let hover = hover_text(&mut client, &uri, at(&text, "3.3] deg", 0));
    assert!(hover.contains("an angle in deg"), "{hover}");

    // Definition of a stdlib skill opens its file.
    let answer = client.request(
        "textDocument/definition",
        text_position(&uri, at(&text, "slide_rot axis", 2)),
    );
    let target = answer["result"]["uri"].as_str().expect("a location");
    assert!(target.ends_with("/stdlib/slide_rot.skill"), "{target}");
    let stdlib_path = target.strip_prefix("file://").unwrap();
    let stdlib_text = std::fs::read_to_string(stdlib_path).unwrap();
    let line = answer["result"]["range"]["start"]["line"].as_u64().unwrap() as usize;
    assert!(stdlib_text
        .lines()
        .nth(line)
        .unwrap()
        .starts_with("skill slide_rot("));

    // Definition of a state used in a statement: its declaration.
    let answer = client.request(
        "textDocument/definition",
        text_position(&uri, at(&text, "-> upright", 4)),
    );
    assert_eq!(
        answer["result"]["range"]["start"],
        at(&text, "upright =", 0)
    );

    // References of a state: its declaration and its uses.
    let answer = client.request(
        "textDocument/references",
        json!({"textDocument": {"uri": uri}, "position": at(&text, "state free", 7),
               "context": {"includeDeclaration": true}}),
    );
    let starts: Vec<Value> = answer["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|location| location["range"]["start"].clone())
        .collect();
    assert_eq!(starts, [at(&text, "free =", 0), at(&text, "free\n  }", 0)]);

    // Completion: skills with their parameters at the start of a statement line, states after
    // `->`, units after a number.
    let line = at(&text, "  make_contact dir [0, -1, 0]", 2);
    let answer = client.request("textDocument/completion", text_position(&uri, line));
    let labels = |answer: &Value| -> Vec<String> {
        answer["result"]
            .as_array()
            .unwrap()
            .iter()
            .map(|item| item["label"].as_str().unwrap().to_string())
            .collect()
    };
    let found = labels(&answer);
    for wanted in ["make_contact", "slide_rot", "depart", "guard", "motion"] {
        assert!(
            found.iter().any(|label| label == wanted),
            "{wanted} in {found:?}"
        );
    }
    let make_contact = answer["result"]
        .as_array()
        .unwrap()
        .iter()
        .find(|item| item["label"] == "make_contact")
        .unwrap();
    assert_eq!(
        make_contact["insertText"],
        "make_contact dir ${1:direction}"
    );
    let answer = client.request(
        "textDocument/completion",
        text_position(&uri, at(&text, "-> corner_on_tower\n", 3)),
    );
    let found = labels(&answer);
    assert!(found.contains(&"corner_on_tower".to_string()), "{found:?}");
    assert!(found.contains(&"seated".to_string()), "{found:?}");
    let answer = client.request(
        "textDocument/completion",
        text_position(&uri, at(&text, "5 mm/s -> edge_on_bottom", 2)),
    );
    let found = labels(&answer);
    assert!(
        found.contains(&"mm/s".to_string()) && found.contains(&"N".to_string()),
        "{found:?}"
    );

    // Document symbols: the states, the task.
    let answer = client.request(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": uri}}),
    );
    let names: Vec<&str> = answer["result"]
        .as_array()
        .unwrap()
        .iter()
        .map(|symbol| symbol["name"].as_str().unwrap())
        .collect();
    assert_eq!(names.len(), 10, "{names:?}");
    assert_eq!(names.last(), Some(&"insert"));

    // Inlay hints: each statement's target indices.
    let answer = client.request(
        "textDocument/inlayHint",
        json!({"textDocument": {"uri": uri},
               "range": {"start": {"line": 0, "character": 0}, "end": {"line": 99, "character": 0}}}),
    );
    let hints = answer["result"].as_array().unwrap();
    assert_eq!(hints.len(), 8, "{answer}");
    assert_eq!(hints[0]["label"], "t(2,1,0) r(2,1,0)");
    assert_eq!(hints[0]["position"], at(&text, "\n  slide dir", 0));

    // The broken copy, as one full-text change: the diagnostics are apo check's on it.
    let bad = broken(&text);
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 2}, "contentChanges": [{"text": bad}]}),
    );
    let diagnostics = client.diagnostics(&uri);
    expected::assert_same(&diagnostics, &path, &bad);
    // The diagnostics as the editor gets them, kept as a golden file (URIs left out: they
    // name this machine's paths).
    let golden: Vec<Value> = diagnostics
        .iter()
        .map(|diagnostic| {
            let mut diagnostic = diagnostic.clone();
            if let Some(related) = diagnostic["relatedInformation"].as_array_mut() {
                for info in related {
                    info["location"]
                        .as_object_mut()
                        .map(|location| location.remove("uri"));
                }
            }
            diagnostic
        })
        .collect();
    insta::assert_json_snapshot!("broken_copy_diagnostics", golden);
    let codes: Vec<&str> = diagnostics
        .iter()
        .map(|d| d["code"].as_str().unwrap())
        .collect();
    assert!(codes.contains(&"apo::check::contract"), "{codes:?}");
    assert!(codes.contains(&"apo::check::name"), "{codes:?}");

    // Back to the right text by one incremental edit of the misspelt name.
    let misspelt = at(&bad, "edge_on_botom", 10);
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 3},
               "contentChanges": [{"range": {"start": misspelt, "end": misspelt}, "text": "t"}]}),
    );
    let fixed_name = bad.replacen("edge_on_botom", "edge_on_bottom", 1);
    let diagnostics = client.diagnostics(&uri);
    expected::assert_same(&diagnostics, &path, &fixed_name);
    assert!(diagnostics.iter().all(|d| d["code"] != "apo::check::name"));

    // Formatting gives apo fmt's text.
    let messy = text.replace("hold peg in hole", "hold   peg in hole  ");
    client.notify(
        "textDocument/didChange",
        json!({"textDocument": {"uri": uri, "version": 4}, "contentChanges": [{"text": messy}]}),
    );
    client.diagnostics(&uri);
    let answer = client.request(
        "textDocument/formatting",
        json!({"textDocument": {"uri": uri}, "options": {"tabSize": 2, "insertSpaces": true}}),
    );
    let edits = answer["result"].as_array().unwrap();
    assert_eq!(edits.len(), 1, "{answer}");
    let formatted = apo::lang::format_source("peg_in_hole.skill", &messy).unwrap();
    assert_eq!(edits[0]["newText"], formatted.as_str());
    assert_eq!(formatted, text);

    client.shutdown();
}

/// The broken copy on disk (with its scene made absolute) is what `apo check` rejects, with
/// the same problems the server reports for the text.
#[test]
fn the_broken_copy_is_what_apo_check_rejects() {
    let (path, text) = example();
    let bad = broken(&text);
    let dir = std::env::temp_dir().join(format!("apo-lsp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = std::fs::canonicalize("../shared/data/apo-viewer/peg_in_hole.pose.list").unwrap();
    let on_disk = bad.replace(
        "\"../../shared/data/apo-viewer/peg_in_hole.pose.list\"",
        &format!("\"{}\"", scene.display()),
    );
    let copy = dir.join("peg_in_hole_broken.skill");
    std::fs::write(&copy, &on_disk).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_apo"))
        .args(["check", copy.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let rendered = String::from_utf8(output.stderr).unwrap();
    let mut client = Client::start();
    let copy_uri = uri(&copy);
    let diagnostics = client.open(&copy_uri, &on_disk);
    expected::assert_same(&diagnostics, &copy, &on_disk);
    for problem in expected::check(&copy, &on_disk) {
        assert!(rendered.contains(&problem.message), "{}", problem.message);
    }
    // And the same problems as the copy beside the example, which finds its scene relatively.
    let beside = expected::check(Path::new(&path), &bad);
    assert_eq!(beside.len(), diagnostics.len());
    client.shutdown();
    let _ = std::fs::remove_dir_all(&dir);
}
