//! The files a run reads and writes, checked together before any work: an output path
//! that cannot be written is found before the run, not after it; an output that is also
//! an input (`replay R --report R`, `--record X --report X`, `read IMG --out IMG`) or two
//! outputs in one file are refused (exit 2) instead of one overwriting the other.

use super::BadInput;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    Input,
    Output,
    /// A folder the run writes files into (created if missing).
    OutputFolder,
}

/// What one run reads and writes, by the flag that named each path.
#[derive(Default)]
pub(crate) struct RunFiles {
    entries: Vec<(String, PathBuf, Role)>,
}

/// The flags whose outputs are pictures (`.svg` or `.png`).
const PICTURE_FLAGS: [&str; 4] = ["--render", "--render-belief", "--plot", "--sheet"];

impl RunFiles {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    fn with(mut self, flag: &str, path: Option<&Path>, role: Role) -> Self {
        if let Some(path) = path {
            self.entries
                .push((flag.to_string(), path.to_path_buf(), role));
        }
        self
    }

    /// A file the run reads (none when not given).
    pub(crate) fn input(self, flag: &str, path: Option<&Path>) -> Self {
        self.with(flag, path, Role::Input)
    }

    /// Files the run reads, all named by one flag or positional.
    #[cfg_attr(not(feature = "onnx"), allow(dead_code))] // the image readers'
    pub(crate) fn inputs(self, flag: &str, paths: &[PathBuf]) -> Self {
        paths
            .iter()
            .fold(self, |files, p| files.with(flag, Some(p), Role::Input))
    }

    /// A file the run writes (`-` for stdout; none when not given).
    pub(crate) fn output(self, flag: &str, path: Option<&Path>) -> Self {
        self.with(flag, path, Role::Output)
    }

    /// A folder the run writes into (none when not given).
    pub(crate) fn output_folder(self, flag: &str, path: Option<&Path>) -> Self {
        self.with(flag, path, Role::OutputFolder)
    }

    /// Every output writable, no output an input or another output.
    pub(crate) fn check(&self) -> Result<(), BadInput> {
        for (flag, path, role) in &self.entries {
            match role {
                Role::Output => check_output(flag, path)?,
                Role::OutputFolder => check_output_folder(flag, path)?,
                Role::Input => {}
            }
        }
        for (i, (flag_a, a, role_a)) in self.entries.iter().enumerate() {
            for (flag_b, b, role_b) in &self.entries[i + 1..] {
                let outputs = [*role_a, *role_b]
                    .iter()
                    .filter(|r| **r != Role::Input)
                    .count();
                if outputs == 0 {
                    continue;
                }
                let stdout = a.as_os_str() == "-" && b.as_os_str() == "-";
                if stdout && outputs == 2 {
                    return Err(BadInput(format!(
                        "{flag_a} - and {flag_b} -: both go to stdout; give one of them a file"
                    )));
                }
                if !stdout && same_file(a, b) {
                    let what = |flag: &str, role: Role| match role {
                        Role::Input => format!("the input {flag}"),
                        _ => format!("the output {flag}"),
                    };
                    return Err(BadInput(format!(
                        "{} is both {} and {}: one would overwrite the other; give the \
                         output another name",
                        b.display(),
                        what(flag_a, *role_a),
                        what(flag_b, *role_b)
                    )));
                }
            }
        }
        Ok(())
    }
}

/// Whether two paths name one file or folder: the same inode when both exist, else the
/// same absolute path once the folder part is resolved (links and `..` included).
fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            return ma.dev() == mb.dev() && ma.ino() == mb.ino();
        }
        #[cfg(not(unix))]
        {
            let _ = (ma, mb);
        }
    }
    match (resolved(a), resolved(b)) {
        (Some(a), Some(b)) => a == b,
        _ => false,
    }
}

/// `path` with its folder resolved to an absolute path (the file itself need not exist).
fn resolved(path: &Path) -> Option<PathBuf> {
    let name = path.file_name()?;
    let folder = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    Some(std::fs::canonicalize(folder).ok()?.join(name))
}

/// An output file named by a flag: a picture's extension, a folder that exists, a file
/// that can be written (opened without truncating; removed again if this check made it).
fn check_output(flag: &str, path: &Path) -> Result<(), BadInput> {
    if path.as_os_str() == "-" {
        return if super::stdout::is_open() {
            Ok(())
        } else {
            Err(BadInput(format!("{flag} -: stdout is closed")))
        };
    }
    if PICTURE_FLAGS.contains(&flag) {
        if flag != "--sheet" {
            super::refuse_unbuilt(flag, "plots", cfg!(feature = "plots"))?;
        }
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        let allowed: &[&str] = if flag == "--sheet" {
            &["png"]
        } else {
            &["svg", "png"]
        };
        if !allowed.contains(&ext.as_str()) {
            return Err(BadInput(format!(
                "{flag} {}: pictures are {}",
                path.display(),
                allowed
                    .iter()
                    .map(|e| format!(".{e}"))
                    .collect::<Vec<_>>()
                    .join(" or ")
            )));
        }
    }
    if path.is_dir() {
        return Err(BadInput(format!(
            "{flag} {}: is a directory; give a file name",
            path.display()
        )));
    }
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !parent.is_dir() {
        return Err(BadInput(format!(
            "{flag} {}: the folder {} does not exist",
            path.display(),
            parent.display()
        )));
    }
    let existed = path.exists();
    match std::fs::OpenOptions::new()
        .append(true)
        .create(true)
        .open(path)
    {
        Ok(_) => {
            if !existed {
                let _ = std::fs::remove_file(path);
            }
            Ok(())
        }
        Err(e) => Err(BadInput(format!(
            "{flag} {}: cannot write: {e}",
            path.display()
        ))),
    }
}

/// An output folder: a folder if it exists; else its nearest existing ancestor is a
/// folder (the run creates the rest).
fn check_output_folder(flag: &str, path: &Path) -> Result<(), BadInput> {
    if path.exists() {
        if !path.is_dir() {
            return Err(BadInput(format!(
                "{flag} {}: is a file, not a folder",
                path.display()
            )));
        }
        return Ok(());
    }
    let mut ancestor = path.parent();
    while let Some(a) = ancestor.filter(|a| !a.as_os_str().is_empty()) {
        if a.exists() {
            if !a.is_dir() {
                return Err(BadInput(format!(
                    "{flag} {}: {} is a file, not a folder",
                    path.display(),
                    a.display()
                )));
            }
            break;
        }
        ancestor = a.parent();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_that_is_an_input_or_another_output_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let rec = dir.path().join("run.jsonl");
        std::fs::write(&rec, "x").unwrap();
        // The same file under another spelling, and a hard link to it.
        let spelt = dir.path().join(".").join("run.jsonl");
        let linked = dir.path().join("link.jsonl");
        std::fs::hard_link(&rec, &linked).unwrap();
        for other in [&rec, &spelt, &linked] {
            let e = RunFiles::new()
                .input("RECORDING", Some(&rec))
                .output("--report", Some(other))
                .check()
                .unwrap_err();
            assert!(
                e.0.contains("both the input RECORDING and the output --report"),
                "{e}"
            );
        }
        let new = dir.path().join("new.json");
        let e = RunFiles::new()
            .output("--record", Some(&new))
            .output("--report", Some(&new))
            .check()
            .unwrap_err();
        assert!(e.0.contains("--record and the output --report"), "{e}");
        let e = RunFiles::new()
            .output("--report", Some(Path::new("-")))
            .output("--tick-log", Some(Path::new("-")))
            .check()
            .unwrap_err();
        assert!(e.0.contains("both go to stdout"), "{e}");
        assert!(RunFiles::new()
            .input("--map", Some(&rec))
            .output("--report", Some(&new))
            .output("--tick-log", Some(Path::new("-")))
            .check()
            .is_ok());
    }

    #[test]
    fn output_folders_and_files_are_checked_for_what_they_are() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("f.txt");
        std::fs::write(&file, "x").unwrap();
        assert!(check_output_folder("--frames-dir", &file).is_err());
        assert!(check_output_folder("--frames-dir", &file.join("sub")).is_err());
        assert!(check_output_folder("--frames-dir", &dir.path().join("a/b")).is_ok());
        assert!(check_output("--out", dir.path()).is_err());
        assert!(check_output("--out", &dir.path().join("no/such.json")).is_err());
        assert!(check_output("--sheet", &dir.path().join("s.svg")).is_err());
        assert!(check_output("--out", &file).is_ok());
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    }
}
