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
        // Each path's identity once; only pairs with an output are compared (`read DIR`
        // may name 100,000 inputs and one output).
        let ids: Vec<Option<Identity>> = self
            .entries
            .iter()
            .map(|(_, path, _)| (path.as_os_str() != "-").then(|| identity(path)).flatten())
            .collect();
        for (o, (flag_o, out, role_o)) in self.entries.iter().enumerate() {
            if *role_o == Role::Input {
                continue;
            }
            for (j, (flag_j, other, role_j)) in self.entries.iter().enumerate() {
                // Two outputs are compared once, from the first of them.
                if j == o || (*role_j != Role::Input && j < o) {
                    continue;
                }
                let (first, second) = if j < o {
                    ((flag_j, *role_j), (flag_o, *role_o))
                } else {
                    ((flag_o, *role_o), (flag_j, *role_j))
                };
                if out.as_os_str() == "-" && other.as_os_str() == "-" {
                    if *role_j != Role::Input {
                        return Err(BadInput(format!(
                            "{} - and {} -: both go to stdout; give one of them a file",
                            first.0, second.0
                        )));
                    }
                    continue;
                }
                if ids[o].is_some() && ids[o] == ids[j] {
                    let what = |flag: &str, role: Role| match role {
                        Role::Input => format!("the input {flag}"),
                        _ => format!("the output {flag}"),
                    };
                    return Err(BadInput(format!(
                        "{} is both {} and {}: one would overwrite the other; give the \
                         output another name",
                        if j < o { out } else { other }.display(),
                        what(first.0, first.1),
                        what(second.0, second.1)
                    )));
                }
            }
        }
        Ok(())
    }
}

/// What a path names: its inode when it exists, else its absolute path once the folder
/// part is resolved (links and `..` included); `None` when neither can be told.
#[derive(PartialEq, Eq)]
enum Identity {
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(path: &Path) -> Option<Identity> {
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(path) {
        use std::os::unix::fs::MetadataExt;
        return Some(Identity::Inode(m.dev(), m.ino()));
    }
    resolved(path).map(Identity::Path)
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
