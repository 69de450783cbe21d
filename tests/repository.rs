//! The repository keeps its promises to users: every document the code cites is in it, and
//! the shell completions the binary prints are valid scripts naming its subcommands.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `docs/NAME.md`, `ARCHITECTURE.md`, `README.md` and `scripts/NAME.sh` named in the code.
fn cited_documents(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (prefix, suffix) in [("docs/", ".md"), ("docs/", ".png"), ("scripts/", ".sh")] {
        let mut rest = text;
        while let Some(at) = rest.find(prefix) {
            let tail = &rest[at + prefix.len()..];
            let name: String = tail
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
                .collect();
            if let Some(stem) = name
                .strip_suffix(suffix)
                .or_else(|| name.find(suffix).map(|i| &name[..i]))
            {
                if !stem.is_empty() {
                    out.push(format!("{prefix}{stem}{suffix}"));
                }
            }
            rest = &rest[at + prefix.len()..];
        }
    }
    for whole in ["ARCHITECTURE.md", "README.md"] {
        if text.contains(whole) {
            out.push(whole.to_string());
        }
    }
    out
}

#[test]
fn every_document_the_code_cites_is_in_the_repository() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("tests"), &mut files);
    let mut cited = 0;
    for file in files {
        // This file names the patterns it looks for.
        if file.ends_with("tests/repository.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for doc in cited_documents(&text) {
            cited += 1;
            assert!(
                root().join(&doc).is_file(),
                "{} cites {doc}, which is not in the repository",
                file.strip_prefix(root()).unwrap_or(&file).display()
            );
        }
    }
    // The code does cite its documents (FORMATS.md alone, many times).
    assert!(cited >= 10, "{cited} citations found");
}

#[test]
fn shell_completions_are_valid_and_name_the_subcommands() {
    let out = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["completions", "bash"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let script = String::from_utf8(out.stdout).unwrap();
    for sub in ["mission", "bench", "read", "signs", "eval", "replay"] {
        assert!(script.contains(sub), "bash completions lack {sub}");
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("signnav.bash");
    std::fs::write(&path, &script).unwrap();
    let check = Command::new("bash").arg("-n").arg(&path).output().unwrap();
    assert!(
        check.status.success(),
        "{}",
        String::from_utf8_lossy(&check.stderr)
    );
    let zsh = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["completions", "zsh"])
        .output()
        .unwrap();
    assert!(zsh.status.success());
    assert!(String::from_utf8_lossy(&zsh.stdout).contains("#compdef signnav"));
    let bad = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["completions", "tcsh"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
}
