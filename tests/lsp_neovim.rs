//! A real editor client: headless Neovim (its built-in LSP client, started as docs/editor.md
//! says) opens a skill program whose first `make_contact` points away from its contact,
//! receives the contract violation at that line, and formats the buffer with `apo lsp`.
//! Neovim is required: `.ci/run` installs Debian's `neovim` when it is missing.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The Lua the editor runs: open the file, start and attach the server, wait for its
/// diagnostics, write them out, format and save. Neovim 0.7's API (Debian's), with the newer
/// formatting call where it exists.
const SCRIPT: &str = r#"
local bin, file, out = os.getenv("APO_BIN"), os.getenv("APO_FILE"), os.getenv("APO_OUT")
vim.cmd("edit " .. file)
local client = vim.lsp.start_client({
  name = "apo",
  cmd = { bin, "lsp" },
  root_dir = vim.fn.fnamemodify(file, ":h"),
})
vim.lsp.buf_attach_client(0, client)
local lines = {}
local ok = vim.wait(60000, function() return #vim.diagnostic.get(0) > 0 end, 50)
if not ok then table.insert(lines, "timeout waiting for diagnostics") end
for _, d in ipairs(vim.diagnostic.get(0)) do
  local code = d.code or (d.user_data and d.user_data.lsp and d.user_data.lsp.code) or "?"
  table.insert(lines, string.format("%d %s %s", d.lnum, code, (d.message:gsub("\n", " "))))
end
if vim.lsp.buf.format then
  vim.lsp.buf.format({ timeout_ms = 20000 })
else
  vim.lsp.buf.formatting_sync(nil, 20000)
end
vim.cmd("write")
vim.fn.writefile(lines, out)
vim.cmd("qa!")
"#;

#[test]
fn neovim_shows_the_contract_violation_and_formats_the_buffer() {
    let found = Command::new("nvim")
        .arg("--version")
        .stdout(Stdio::null())
        .status();
    assert!(
        found.is_ok_and(|status| status.success()),
        "nvim is missing: install Debian's neovim (`apt-get install -y neovim`; .ci/run does)"
    );
    let dir = std::env::temp_dir().join(format!("apo-nvim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = std::fs::canonicalize("../shared/data/apo-viewer/peg_in_hole.pose.list").unwrap();
    let canonical = std::fs::read_to_string("examples/peg_in_hole.skill")
        .unwrap()
        .replace(
            "\"../../shared/data/apo-viewer/peg_in_hole.pose.list\"",
            &format!("\"{}\"", scene.display()),
        )
        .replacen(
            "make_contact dir [-0.3, -0.954, 0]",
            "make_contact dir [0.3, 0.954, 0]",
            1,
        );
    // Not in canonical form: extra spaces the formatter removes.
    let messy = canonical.replacen("hold peg in hole", "hold  peg   in hole", 1);
    let file = dir.join("pointing_away.skill");
    std::fs::write(&file, &messy).unwrap();
    let script = dir.join("session.lua");
    std::fs::write(&script, SCRIPT).unwrap();
    let out = dir.join("diagnostics.txt");

    let mut editor = Command::new("nvim")
        .args(["--headless", "--clean", "-n", "-c"])
        .arg(format!("luafile {}", script.display()))
        .env("APO_BIN", env!("CARGO_BIN_EXE_apo"))
        .env("APO_FILE", &file)
        .env("APO_OUT", &out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(status) = editor.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            let _ = editor.kill();
            panic!("nvim did not finish its session");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "nvim exited with {status}");

    let diagnostics = std::fs::read_to_string(&out).unwrap();
    let line = messy
        .lines()
        .position(|line| line.contains("make_contact dir [0.3, 0.954, 0]"))
        .unwrap();
    let violation = diagnostics
        .lines()
        .find(|entry| entry.contains("apo::check::contract"))
        .unwrap_or_else(|| panic!("no contract violation in:\n{diagnostics}"));
    assert!(
        violation.starts_with(&format!("{line} ")),
        "at the wrong line (want {line}): {violation}"
    );
    assert!(
        violation.contains("breaks `ensures blocked(dir)`"),
        "{violation}"
    );

    let formatted = std::fs::read_to_string(&file).unwrap();
    assert_eq!(formatted, canonical, "the buffer was not formatted");
    let _ = std::fs::remove_dir_all(Path::new(&dir));
}
