//! The repository keeps its promises to users: every document the code cites is in it, the
//! shell completions the binary prints are valid scripts naming its subcommands, and the
//! dependency rules of ARCHITECTURE.md hold (the core crate reaches no network, ONNX, image
//! or ROS crate; only the command line reaches the ROS bridge and the pictures; library
//! functions fail with typed errors; every module says first what it owns; no module
//! imports one that imports it back).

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
    rust_files(&root().join("crates"), &mut files);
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

/// Crates the core must never depend on, directly or not: networking and servers, the ONNX
/// runtime and tokenizers, images and plotting, async runtimes, DDS and ROS 2.
const NOT_IN_THE_CORE: &[&str] = &[
    "reqwest",
    "hyper",
    "axum",
    "h2",
    "rustls",
    "tokio",
    "mio",
    "ort",
    "ort-sys",
    "tokenizers",
    "image",
    "imageproc",
    "plotters",
    "ab_glyph",
    "ros2-client",
    "rustdds",
    "rayon",
];

/// The crates `cargo tree` lists for `package` built with `features` (cargo's flags).
fn crates_of(package: &str, features: &[&str]) -> std::collections::BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .current_dir(root())
        .args(["tree", "--offline", "--package", package])
        .args(features)
        .args([
            "--edges",
            "normal,build",
            "--prefix",
            "none",
            "--format",
            "{p}",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

#[test]
fn the_core_crate_depends_on_no_network_onnx_image_or_ros_crate() {
    let crates = crates_of("signnav-core", &["--all-features"]);
    // The listing is real: the core's own crates are in it.
    for needed in ["signnav-core", "bonsai-bt", "petgraph", "nalgebra"] {
        assert!(crates.contains(needed), "{needed} missing from {crates:?}");
    }
    let forbidden: Vec<&&str> = NOT_IN_THE_CORE
        .iter()
        .filter(|c| crates.contains(**c))
        .collect();
    assert!(
        forbidden.is_empty(),
        "signnav-core depends on {forbidden:?}; move that code out of the core (ARCHITECTURE.md)"
    );
}

/// The heavy crates and the features of the root crate that bring them in.
const HEAVY_CRATES: [(&str, &str); 6] = [
    ("ort", "onnx"),
    ("tokenizers", "onnx"),
    ("reqwest", "vlm"),
    ("axum", "vlm"),
    ("plotters", "plots"),
    ("ros2-client", "ros"),
];

#[test]
fn the_heavy_crates_come_only_with_the_features_that_use_them() {
    let lean = crates_of("signnav", &["--no-default-features"]);
    assert!(
        lean.contains("signnav-core") && lean.contains("clap"),
        "{lean:?}"
    );
    for (krate, feature) in HEAVY_CRATES {
        assert!(
            !lean.contains(krate),
            "signnav --no-default-features depends on {krate}: put it behind `{feature}`"
        );
        let with = crates_of("signnav", &["--no-default-features", "--features", feature]);
        assert!(
            with.contains(krate),
            "`{feature}` does not bring in {krate}"
        );
    }
}

/// The `crate::MODULE` paths a file names.
fn modules_named(text: &str) -> std::collections::BTreeSet<String> {
    let mut out = std::collections::BTreeSet::new();
    let mut rest = text;
    while let Some(at) = rest.find("crate::") {
        let tail = &rest[at + "crate::".len()..];
        let name: String = tail
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || *c == '_')
            .collect();
        if !name.is_empty() {
            out.insert(name);
        }
        rest = tail;
    }
    out
}

#[test]
fn only_the_command_line_reaches_the_ros_bridge_and_the_pictures() {
    // (module, the modules that may name it besides itself and `cli`)
    let rules: [(&str, &[&str]); 3] = [("cli", &[]), ("ros", &[]), ("render", &[])];
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut checked = 0;
    for file in &files {
        let relative = file.strip_prefix(root().join("src")).unwrap();
        let owner = relative
            .components()
            .next()
            .and_then(|c| c.as_os_str().to_str())
            .map(|s| s.trim_end_matches(".rs").to_string())
            .unwrap();
        if owner == "cli" || owner == "main" || owner == "lib" {
            continue;
        }
        let named = modules_named(&std::fs::read_to_string(file).unwrap());
        for (module, allowed) in rules {
            if owner == module || allowed.contains(&owner.as_str()) {
                continue;
            }
            checked += 1;
            assert!(
                !named.contains(module),
                "src/{} names crate::{module}; only the command line may (ARCHITECTURE.md)",
                relative.display()
            );
        }
    }
    assert!(checked > 50, "only {checked} file/rule pairs checked");
}

#[test]
fn perception_names_neither_the_simulator_nor_the_benchmarks() {
    // (module, the modules it may not name): real perception is what the simulator runs,
    // never the other way round, and neither depends on how it is scored.
    let rules: [(&str, &[&str]); 2] = [
        ("perception", &["sim", "eval", "bench", "replay"]),
        ("sim", &["eval", "bench", "replay"]),
    ];
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    let mut checked = 0;
    for (module, forbidden) in rules {
        for file in files.iter().filter(|f| {
            f.strip_prefix(root().join("src").join(module)).is_ok()
                || f.ends_with(format!("src/{module}.rs"))
        }) {
            checked += 1;
            let named = modules_named(&std::fs::read_to_string(file).unwrap());
            for f in forbidden {
                assert!(
                    !named.contains(*f),
                    "{} names crate::{f} (ARCHITECTURE.md: {module} may not)",
                    file.strip_prefix(root()).unwrap_or(file).display()
                );
            }
        }
    }
    assert!(checked > 20, "only {checked} files checked");
}

/// Whether `text` is a source file over 600 lines whose `//!` header does not say why
/// it is long ("Long because ...").
fn long_without_a_reason(text: &str) -> bool {
    if text.lines().count() <= 600 {
        return false;
    }
    let header: String = text
        .lines()
        .take_while(|l| l.starts_with("//!"))
        .collect::<Vec<_>>()
        .join("\n");
    !header.contains("Long because")
}

/// A source file over 600 lines says in its header why it is long (ARCHITECTURE.md):
/// long files are split along what they own, or keep a reason that a reader can judge.
#[test]
fn every_long_source_file_says_why_in_its_header() {
    // The check itself, on a file made up here (no source file is over 600 lines today).
    let body = "fn f() {}\n".repeat(601);
    assert!(long_without_a_reason(&format!("//! A part.\n{body}")));
    assert!(!long_without_a_reason(&format!(
        "//! A part.\n//! Long because it is one table.\n{body}"
    )));
    assert!(!long_without_a_reason("//! A part.\nfn f() {}\n"));
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("crates"), &mut files);
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        assert!(
            !long_without_a_reason(&text),
            "{} has {} lines and its header does not say why (\"Long because ...\")",
            file.strip_prefix(root()).unwrap_or(file).display(),
            text.lines().count()
        );
    }
    assert!(files.len() > 50, "only {} files found", files.len());
}

/// `pub` means API (ARCHITECTURE.md): both library crates deny themselves `pub` items no
/// user can reach, and the command line is the binary's module, not the library's.
#[test]
fn pub_is_the_api_and_the_command_line_is_the_binarys() {
    for lib in ["src/lib.rs", "crates/signnav-core/src/lib.rs"] {
        let text = std::fs::read_to_string(root().join(lib)).unwrap();
        assert!(
            text.contains("#![warn(unreachable_pub)]"),
            "{lib} no longer lints unreachable_pub"
        );
    }
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    assert!(
        !lib.lines()
            .any(|l| l.trim_start().starts_with("pub mod cli")
                || l.trim_start().starts_with("mod cli")),
        "src/lib.rs declares the command line; it belongs to src/main.rs"
    );
    let main = std::fs::read_to_string(root().join("src/main.rs")).unwrap();
    assert!(main.contains("mod cli;"), "src/main.rs does not own `cli`");
}

/// The `pub fn` signatures in `text` whose error is a bare `String` (a signature is read
/// from `pub fn` to its body or `;`, so split lines count).
fn string_errors_in_pub_fns(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("pub fn ") {
        let tail = &rest[at..];
        let end = tail.find(['{', ';']).unwrap_or(tail.len());
        let signature: String = tail[..end].split_whitespace().collect::<Vec<_>>().join(" ");
        if let Some(returns) = signature.split("->").nth(1) {
            let returns = returns.trim();
            if returns.contains("Result<") && returns.ends_with(", String>") {
                out.push(signature.clone());
            }
        }
        rest = &rest[at + "pub fn ".len()..];
    }
    out
}

/// Library boundaries fail with typed errors (ARCHITECTURE.md): no `pub fn` of either
/// library crate returns `Result<_, String>`. (The command line's clap value parsers do,
/// as clap expects, and they are the binary's.)
#[test]
fn library_functions_fail_with_typed_errors() {
    assert_eq!(
        string_errors_in_pub_fns("pub fn a(\n  x: u8,\n) -> Result<u8, String> {"),
        vec!["pub fn a( x: u8, ) -> Result<u8, String>".to_string()]
    );
    assert!(string_errors_in_pub_fns("pub fn b() -> Result<u8, Vec<String>>;").is_empty());
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("crates"), &mut files);
    let cli = root().join("src/cli");
    let mut found = Vec::new();
    for file in files.iter().filter(|f| !f.starts_with(&cli)) {
        let text = std::fs::read_to_string(file).unwrap();
        for signature in string_errors_in_pub_fns(&text) {
            found.push(format!(
                "{}: {signature}",
                file.strip_prefix(root()).unwrap_or(file).display()
            ));
        }
    }
    assert!(
        found.is_empty(),
        "String errors at library boundaries:\n{}",
        found.join("\n")
    );
}

/// Every source file opens with a `//!` line that says what the module owns.
#[test]
fn every_source_file_says_what_it_owns_first() {
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("crates"), &mut files);
    let silent: Vec<String> = files
        .iter()
        .filter(|f| {
            let text = std::fs::read_to_string(f).unwrap();
            !text.lines().next().is_some_and(|l| l.starts_with("//! "))
        })
        .map(|f| f.strip_prefix(root()).unwrap_or(f).display().to_string())
        .collect();
    assert!(
        silent.is_empty(),
        "files without a first `//!` line: {silent:?}"
    );
}

/// A file named from outside is read through `input_file` (regular files only, sizes
/// bounded), never opened directly: a FIFO blocks `open` forever and `/dev/zero` never
/// ends. Test modules, the kernel's `/proc` files and the few files opened after
/// `input_file` checked them are the exceptions, each with its reason.
#[test]
fn files_from_outside_are_read_through_input_file() {
    const EXCEPTIONS: [(&str, &str); 2] = [
        // Opened to stream XML or PBF after `input_file::open` checked the same path.
        ("src/osm/mod.rs", "File::open(path)"),
        // The OCR dictionary from the models folder, next to models ort loads itself.
        ("src/perception/ocr/mod.rs", "read_to_string(&dict)"),
    ];
    let mut files = Vec::new();
    rust_files(&root().join("src"), &mut files);
    rust_files(&root().join("crates"), &mut files);
    let mut found = Vec::new();
    for f in &files {
        let name = f.strip_prefix(root()).unwrap_or(f).display().to_string();
        if name.ends_with("input_file.rs") {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap_or_default();
        for (i, line) in code.lines().enumerate() {
            let reads = [
                "fs::read_to_string(",
                "fs::read(",
                "File::open(",
                "image::open(",
            ]
            .iter()
            .any(|call| line.contains(call));
            let excepted = line.contains("\"/proc/")
                || EXCEPTIONS
                    .iter()
                    .any(|(file, call)| name == *file && line.contains(call));
            if reads && !excepted && !line.trim_start().starts_with("//") {
                found.push(format!("{name}:{}: {}", i + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "files read without input_file's bounds:\n{}",
        found.join("\n")
    );
}

/// The modules under `dir` and what each names with one of `prefixes` (`crate::` for a
/// crate's top-level modules, every file of a module directory counted; `super::` and
/// the directory's own `crate::` path for the sibling files of one module directory,
/// a subdirectory counted by its `mod.rs`, whose `super::` is theirs). Comments are left
/// out: a doc link is no dependency.
fn module_graph(
    dir: &Path,
    prefixes: &[String],
    with_subdirectories: bool,
) -> std::collections::BTreeMap<String, std::collections::BTreeSet<String>> {
    let mut files_of: std::collections::BTreeMap<String, Vec<PathBuf>> = Default::default();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if let Some(stem) = name.strip_suffix(".rs") {
            if !matches!(stem, "lib" | "main" | "mod") {
                files_of.entry(stem.to_string()).or_default().push(path);
            }
        } else if path.is_dir() && with_subdirectories {
            let mut files = Vec::new();
            rust_files(&path, &mut files);
            files_of.entry(name).or_default().extend(files);
        } else if path.join("mod.rs").is_file() {
            files_of.entry(name).or_default().push(path.join("mod.rs"));
        }
    }
    let mut graph = std::collections::BTreeMap::new();
    for (module, files) in &files_of {
        let mut named = std::collections::BTreeSet::new();
        for file in files {
            let text = std::fs::read_to_string(file).unwrap();
            // What a module's own tests use is no dependency of the module.
            for line in text.lines().take_while(|l| l.trim() != "#[cfg(test)]") {
                let code = line.split("//").next().unwrap_or("");
                for other in names_after(code, prefixes) {
                    if other != *module && files_of.contains_key(&other) {
                        named.insert(other);
                    }
                }
            }
        }
        graph.insert(module.clone(), named);
    }
    graph
}

/// The first path segment after each of `prefixes` in `code`, and each item of a brace
/// group there (`super::{a, b::c}` names `a` and `b`).
fn names_after(code: &str, prefixes: &[String]) -> Vec<String> {
    let word = |s: &str| -> String {
        s.trim_start()
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut names = Vec::new();
    for prefix in prefixes {
        let mut from = 0;
        while let Some(found) = code[from..].find(prefix.as_str()) {
            let at = from + found;
            from = at + prefix.len();
            // A whole first segment: not the end of a longer name or path
            // (`super::super::x` is the grandparent's, no sibling).
            let before = code[..at].chars().last();
            if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let tail = &code[from..];
            if let Some(group) = tail.strip_prefix('{') {
                let group = group.split('}').next().unwrap_or("");
                names.extend(group.split(',').map(word).filter(|w| !w.is_empty()));
            } else {
                let next = word(tail);
                if next != "super" && !next.is_empty() {
                    names.push(next);
                }
            }
        }
    }
    names
}

/// Every folder under `dir` (itself included) that holds Rust files.
fn module_dirs(dir: &Path, out: &mut Vec<PathBuf>) {
    if std::fs::read_dir(dir)
        .unwrap()
        .any(|e| e.unwrap().path().extension().is_some_and(|x| x == "rs"))
    {
        out.push(dir.to_path_buf());
    }
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            module_dirs(&path, out);
        }
    }
}

/// A cycle in `graph`, as the modules along it, if there is one.
fn a_cycle(
    graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
) -> Option<Vec<String>> {
    fn visit(
        graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
        module: &str,
        path: &mut Vec<String>,
        done: &mut std::collections::BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = path.iter().position(|m| m == module) {
            let mut cycle = path[at..].to_vec();
            cycle.push(module.to_string());
            return Some(cycle);
        }
        if done.contains(module) {
            return None;
        }
        path.push(module.to_string());
        for next in graph.get(module).into_iter().flatten() {
            if let Some(cycle) = visit(graph, next, path, done) {
                return Some(cycle);
            }
        }
        path.pop();
        done.insert(module.to_string());
        None
    }
    let mut done = std::collections::BTreeSet::new();
    graph
        .keys()
        .find_map(|m| visit(graph, m, &mut Vec::new(), &mut done))
}

/// The modules depend on each other one way (ARCHITECTURE.md): no import cycle among a
/// crate's top-level modules, or among the files of any one module directory (the issues
/// that asked for this found bench <-> mission <-> sim <-> vlm, cli/ros <->
/// cli/ros_mission, ros/navigate <-> ros/sim_robot, and later robot_world's boards <->
/// tracker, board_drawing's styles <-> arrow_glyphs, sim's perception <->
/// offline_perception).
#[test]
fn no_module_imports_one_that_imports_it_back() {
    let cyclic: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> = [
        ("a", vec!["b"]),
        ("b", vec!["c"]),
        ("c", vec!["a"]),
        ("d", vec![]),
    ]
    .into_iter()
    .map(|(m, n)| (m.to_string(), n.into_iter().map(String::from).collect()))
    .collect();
    assert_eq!(a_cycle(&cyclic).map(|c| c.len()), Some(4));
    let prefixes = ["super::".to_string(), "crate::sim::".to_string()];
    assert_eq!(
        names_after(
            "use super::{perception::X, tracker}; crate::sim::faults::f(); super::super::up",
            &prefixes
        ),
        vec!["perception", "tracker", "faults"]
    );
    let mut checked = 0;
    for crate_src in ["src", "crates/signnav-core/src"] {
        let crate_src = root().join(crate_src);
        let graph = module_graph(&crate_src, &["crate::".to_string()], true);
        assert!(
            graph.len() > 3,
            "{}: only {} modules",
            crate_src.display(),
            graph.len()
        );
        assert!(
            graph.values().any(|named| !named.is_empty()),
            "{}: no module names another, so the check reads nothing",
            crate_src.display()
        );
        if let Some(cycle) = a_cycle(&graph) {
            panic!(
                "{}: an import cycle: {}",
                crate_src.display(),
                cycle.join(" -> ")
            );
        }
        let mut dirs = Vec::new();
        module_dirs(&crate_src, &mut dirs);
        for dir in dirs {
            let relative = dir
                .strip_prefix(&crate_src)
                .unwrap()
                .to_string_lossy()
                .replace('/', "::");
            let mut prefixes = vec!["super::".to_string()];
            if !relative.is_empty() {
                prefixes.push(format!("crate::{relative}::"));
            }
            let graph = module_graph(&dir, &prefixes, false);
            checked += usize::from(graph.values().any(|named| !named.is_empty()));
            if let Some(cycle) = a_cycle(&graph) {
                panic!("{}: an import cycle: {}", dir.display(), cycle.join(" -> "));
            }
        }
    }
    // Folders whose files name each other: enough that the check reads something.
    assert!(
        checked >= 10,
        "only {checked} module folders with imports among their files"
    );
}

/// The README's glossary of the bench table is the one `bench --help` prints, word for
/// word, so the two cannot drift apart.
#[test]
fn the_readme_explains_the_bench_columns_as_bench_help_does() {
    let help = std::process::Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["bench", "--help"])
        .output()
        .expect("run signnav bench --help");
    let help = String::from_utf8_lossy(&help.stdout);
    let start = help
        .find("Columns of the table:")
        .expect("a glossary in --help");
    let glossary: Vec<&str> = help[start..]
        .lines()
        .take_while(|l| !l.trim().is_empty())
        .collect();
    assert!(glossary.len() > 10, "{glossary:?}");
    assert!(glossary
        .iter()
        .any(|l| l.trim_start().starts_with("belief ms")));
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        readme.contains(&glossary.join("\n")),
        "README.md lacks the glossary `bench --help` prints"
    );
}
