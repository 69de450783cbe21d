//! Command-line front end: one module per subcommand.

mod bench;
#[cfg(all(feature = "onnx", feature = "vlm"))]
mod detect;
mod eval;
mod map;
mod mission;
#[cfg(feature = "onnx")]
mod ocr;
mod parse;
#[cfg(feature = "onnx")]
mod read;
mod replay;
#[cfg(feature = "ros")]
mod ros;
#[cfg(feature = "ros")]
mod ros_live;
#[cfg(feature = "ros")]
mod ros_mission;
mod run_files;
mod run_streams;
mod shared_args;
mod signals;
mod signs;
#[cfg(feature = "ros")]
mod sim_robot;
pub(crate) mod stdout;
mod tree;
#[cfg(feature = "onnx")]
mod trigger;
#[cfg(feature = "onnx")]
mod trigger_bench;
#[cfg(all(feature = "vlm", feature = "onnx"))]
mod vlm_replay;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// What `--help` says about the subcommands this build left out (they are hidden).
const LEFT_OUT: &str = if cfg!(feature = "ros") {
    ""
} else {
    "A robot over ROS 2 (`ros mission`, `ros watch`, `sim-robot`) needs the `ros` feature, \
     which this build was built without: `cargo install --path . --features ros` (or \
     `cargo build --release --features ros`)."
};

#[derive(Parser)]
#[command(
    name = "signnav",
    version,
    about = "A robot that finds its way by reading navigational signs",
    after_help = LEFT_OUT
)]
struct Cli {
    /// Only print errors.
    #[arg(short, long, global = true)]
    quiet: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a goal-directed mission in the simulator.
    Mission(Box<mission::MissionArgs>),
    /// Check floor plans and place signs on them.
    #[command(subcommand)]
    Map(map::MapCommand),
    /// Inspect behaviour trees.
    #[command(subcommand)]
    Tree(tree::TreeCommand),
    /// Re-run the tree offline on a recording.
    Replay(replay::ReplayArgs),
    /// Benchmark navigation: random starts and goals, in parallel.
    #[command(after_long_help = bench::COLUMNS)]
    Bench(bench::BenchArgs),
    /// The paper's perception metrics on the released data.
    #[command(subcommand)]
    Eval(eval::EvalCommand),
    /// Detect sign boards in images (built-in, ONNX or VLM detector).
    #[cfg(all(feature = "onnx", feature = "vlm"))]
    Detect(detect::DetectArgs),
    /// Read the text in an image (PP-OCRv6 tiny).
    #[cfg(feature = "onnx")]
    Ocr(ocr::OcrArgs),
    /// Would this frame wake the sign detector? (OCR trigger, fuzzy place matching.)
    #[cfg(feature = "onnx")]
    Trigger(trigger::TriggerArgs),
    /// Benchmark the trigger on a rendered 640x480 camera stream.
    #[cfg(feature = "onnx")]
    TriggerBench(trigger_bench::TriggerBenchArgs),
    /// Read one sign image with a VLM and print the voted reading (JSON).
    #[cfg(feature = "vlm")]
    Parse(parse::ParseArgs),
    /// Read sign crops offline (OCR + arrow and pictogram shapes + layout), no network.
    #[cfg(feature = "onnx")]
    Read(read::ReadArgs),
    /// Generated sign sets for benchmarking sign readers.
    #[command(subcommand)]
    Signs(signs::SignsCommand),
    /// Print a shell completion script: `signnav completions bash > ~/.local/share/bash-completion/completions/signnav`.
    Completions {
        /// bash, zsh, fish, elvish or powershell.
        #[arg(value_enum)]
        shell: clap_complete::Shell,
    },
    /// The simulator as a ROS 2 robot: camera, depth, odometry over DDS (feature `ros`).
    #[cfg(feature = "ros")]
    SimRobot(sim_robot::SimRobotArgs),
    /// The ROS 2 bridge (feature `ros`).
    #[cfg(feature = "ros")]
    #[command(subcommand)]
    Ros(ros::RosCommand),
    /// Serve recorded VLM answers over the OpenAI and Gemini wire formats.
    #[cfg(all(feature = "vlm", feature = "onnx"))]
    VlmReplay(vlm_replay::VlmReplayArgs),
    // The subcommands a build left out are still taken (hidden), so the user hears which
    // feature to build in rather than "unrecognized subcommand".
    #[cfg(not(feature = "ros"))]
    #[command(hide = true, disable_help_flag = true)]
    SimRobot(NotBuilt),
    #[cfg(not(feature = "ros"))]
    #[command(hide = true, disable_help_flag = true)]
    Ros(NotBuilt),
    #[cfg(not(all(feature = "onnx", feature = "vlm")))]
    #[command(hide = true, disable_help_flag = true)]
    Detect(NotBuilt),
    #[cfg(not(feature = "onnx"))]
    #[command(hide = true, disable_help_flag = true)]
    Ocr(NotBuilt),
    #[cfg(not(feature = "onnx"))]
    #[command(hide = true, disable_help_flag = true)]
    Trigger(NotBuilt),
    #[cfg(not(feature = "onnx"))]
    #[command(hide = true, disable_help_flag = true)]
    TriggerBench(NotBuilt),
    #[cfg(not(feature = "vlm"))]
    #[command(hide = true, disable_help_flag = true)]
    Parse(NotBuilt),
    #[cfg(not(feature = "onnx"))]
    #[command(hide = true, disable_help_flag = true)]
    Read(NotBuilt),
    #[cfg(not(all(feature = "vlm", feature = "onnx")))]
    #[command(hide = true, disable_help_flag = true)]
    VlmReplay(NotBuilt),
}

/// The arguments of a subcommand this build left out: taken as they come.
#[derive(clap::Args)]
#[allow(dead_code)] // every subcommand is built in a default build
struct NotBuilt {
    /// Whatever was given.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// The error for a subcommand this build left out: which features it needs.
#[allow(dead_code)] // every subcommand is built in a default build
fn not_built(subcommand: &str, features: &str) -> anyhow::Result<Outcome> {
    Err(unbuilt(&format!("signnav {subcommand}"), features).into())
}

/// Refuses, before any work, an option that needs a cargo feature this build left out
/// (`built` is `cfg!(feature = ...)`), saying how to build it in.
pub(crate) fn refuse_unbuilt(option: &str, feature: &str, built: bool) -> Result<(), BadInput> {
    if built {
        Ok(())
    } else {
        Err(unbuilt(option, feature))
    }
}

/// What [`refuse_unbuilt`] and a left-out subcommand say: the features (comma-separated)
/// and how to build them in.
pub(crate) fn unbuilt(option: &str, features: &str) -> BadInput {
    let noun = if features.contains(',') {
        "features"
    } else {
        "feature"
    };
    BadInput(format!(
        "{option} needs the `{features}` {noun}, which this signnav was built without: \
         build it with `cargo build --release --features {features}` (or \
         `cargo install --path . --features {features}`)"
    ))
}

/// The OCR models a command needs, checked before its work: missing models are bad
/// input (exit 2, naming where they are looked for), not a failed run.
#[cfg(feature = "onnx")]
pub(crate) fn require_ocr_models() -> Result<(), BadInput> {
    signnav::perception::ocr::OcrEngine::check_files(&signnav::onnx_runtime::models_dir())
        .map_err(|e| BadInput(e.to_string()))
}

/// Bad input from the user: exit status 2 with the reason.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// What a subcommand ended with when it did not fail on bad input.
pub enum Outcome {
    Success,
    Failed,
}

/// The command line as clap parses it: every subcommand takes negative numbers as values
/// (`--heading-deg -90` is a heading, not an unknown flag `-9`).
fn command() -> clap::Command {
    fn with_negative_numbers(cmd: clap::Command) -> clap::Command {
        let names: Vec<String> = cmd
            .get_subcommands()
            .map(|s| s.get_name().to_string())
            .collect();
        names
            .into_iter()
            .fold(cmd.allow_negative_numbers(true), |cmd, name| {
                cmd.mut_subcommand(name, with_negative_numbers)
            })
    }
    use clap::CommandFactory;
    with_negative_numbers(Cli::command())
}

pub fn main() -> ExitCode {
    use clap::FromArgMatches;
    let cli = match command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    // RustDDS warns about every discovery hiccup on loopback; keep its errors only.
    let filter = if cli.quiet {
        "error"
    } else {
        "warn,rustdds=error,ros2_client::distributions=error"
    };
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_env("SIGNNAV_LOG")
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(filter)),
        )
        .with_writer(std::io::stderr)
        .init();
    signals::install();
    let result = match cli.command {
        Command::Mission(args) => mission::run(*args, cli.quiet),
        Command::Map(cmd) => map::run(cmd, cli.quiet),
        Command::Tree(cmd) => tree::run(cmd),
        Command::Replay(args) => replay::run(args, cli.quiet),
        Command::Bench(args) => bench::run(args, cli.quiet),
        Command::Eval(cmd) => eval::run(cmd, cli.quiet),
        #[cfg(feature = "vlm")]
        Command::Parse(args) => parse::run(args),
        #[cfg(feature = "onnx")]
        Command::Read(args) => read::run(args, cli.quiet),
        Command::Signs(cmd) => signs::run(cmd, cli.quiet),
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "signnav", &mut script);
            stdout::out!("{}", String::from_utf8_lossy(&script))
                .map(|()| Outcome::Success)
                .map_err(anyhow::Error::from)
        }
        #[cfg(feature = "onnx")]
        Command::Ocr(args) => ocr::run(args),
        #[cfg(all(feature = "onnx", feature = "vlm"))]
        Command::Detect(args) => detect::run(args, cli.quiet),
        #[cfg(feature = "onnx")]
        Command::Trigger(args) => trigger::run(args),
        #[cfg(feature = "onnx")]
        Command::TriggerBench(args) => trigger_bench::run(args, cli.quiet),
        #[cfg(all(feature = "vlm", feature = "onnx"))]
        Command::VlmReplay(args) => vlm_replay::run(args, cli.quiet),
        #[cfg(feature = "ros")]
        Command::SimRobot(args) => sim_robot::run(args, cli.quiet),
        #[cfg(feature = "ros")]
        Command::Ros(cmd) => ros::run(cmd, cli.quiet),
        #[cfg(not(feature = "ros"))]
        Command::SimRobot(_) => not_built("sim-robot", "ros"),
        #[cfg(not(feature = "ros"))]
        Command::Ros(_) => not_built("ros", "ros"),
        #[cfg(not(all(feature = "onnx", feature = "vlm")))]
        Command::Detect(_) => not_built("detect", "onnx,vlm"),
        #[cfg(not(feature = "onnx"))]
        Command::Ocr(_) => not_built("ocr", "onnx"),
        #[cfg(not(feature = "onnx"))]
        Command::Trigger(_) => not_built("trigger", "onnx"),
        #[cfg(not(feature = "onnx"))]
        Command::TriggerBench(_) => not_built("trigger-bench", "onnx"),
        #[cfg(not(feature = "vlm"))]
        Command::Parse(_) => not_built("parse", "vlm"),
        #[cfg(not(feature = "onnx"))]
        Command::Read(_) => not_built("read", "onnx"),
        #[cfg(not(all(feature = "vlm", feature = "onnx")))]
        Command::VlmReplay(_) => not_built("vlm-replay", "vlm,onnx"),
    };
    match result {
        Ok(Outcome::Success) => ExitCode::SUCCESS,
        Ok(Outcome::Failed) => ExitCode::from(1),
        Err(e) => {
            // Not eprintln!: a full or closed stderr must not turn an error into a panic.
            use std::io::Write;
            if let Some(bad) = e.downcast_ref::<BadInput>() {
                let _ = writeln!(std::io::stderr(), "{}", capped(&format!("error: {bad}")));
                return ExitCode::from(2);
            }
            let _ = writeln!(std::io::stderr(), "{}", capped(&format!("error: {e:#}")));
            ExitCode::from(1)
        }
    }
}

/// Longest error line printed whole: longer ones quote something from outside.
const MAX_ERROR_LINE_CHARS: usize = 1000;

/// `text` with every line over [`MAX_ERROR_LINE_CHARS`] cut to its first 300 characters
/// and its length.
fn capped(text: &str) -> String {
    text.split_inclusive('\n')
        .map(|line| {
            let n = line.trim_end_matches('\n').chars().count();
            if n <= MAX_ERROR_LINE_CHARS {
                line.to_string()
            } else {
                let head: String = line.chars().take(300).collect();
                let newline = if line.ends_with('\n') { "\n" } else { "" };
                format!("{head}... ({n} characters){newline}")
            }
        })
        .collect()
}

/// What clap's own answers end with: help and version on stdout (exit 1 when stdout
/// cannot take them, not 0), usage errors on stderr with exit 2.
fn clap_exit(e: &clap::Error) -> ExitCode {
    use std::io::Write;
    if !e.use_stderr() && !stdout::is_open() {
        let _ = writeln!(
            std::io::stderr(),
            "error: writing to stdout: stdout is closed"
        );
        return ExitCode::from(1);
    }
    let code = ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2));
    // A value quoted back megabytes long (`--goal $(cat big)`) is cut; colours are kept
    // where nothing needs cutting.
    let plain = e.render().to_string();
    if e.use_stderr() && capped(&plain) != plain {
        let _ = write!(std::io::stderr(), "{}", capped(&plain));
        return code;
    }
    match e.print() {
        Ok(()) => code,
        Err(io) => {
            let _ = writeln!(std::io::stderr(), "error: writing to stdout: {io}");
            ExitCode::from(1)
        }
    }
}

/// A progress bar on stderr for `len` items (hidden when `quiet`; indicatif draws nothing
/// when stderr is no terminal).
pub(crate) fn progress_bar(len: u64, unit: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "[{{bar:30}}] {{pos}}/{{len}} {unit} {{elapsed}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// A spinner on stderr for work of unknown length: `message`, the count of `unit` done
/// (`inc`; no count when `unit` is empty) and the time taken, redrawn ten times a second
/// so a single long step shows it is alive (hidden when `quiet`; indicatif draws nothing
/// when stderr is no terminal).
pub(crate) fn spinner(message: &str, unit: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new_spinner();
    bar.set_style(
        indicatif::ProgressStyle::with_template(&if unit.is_empty() {
            format!("{{spinner}} {message} {{elapsed}}")
        } else {
            format!("{{spinner}} {message}: {{pos}} {unit} {{elapsed}}")
        })
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(100));
    bar
}

/// Writes text to a file, or to stdout for `-`.
pub(crate) fn write_output(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    if path.as_os_str() == "-" {
        stdout::outln!("{text}")?;
        Ok(())
    } else {
        std::fs::write(path, format!("{text}\n"))
            .with_context(|| format!("writing {}", path.display()))
    }
}

/// Loads a floor plan, or the embedded hospital when no path is given. Bad files are
/// [`BadInput`].
pub(crate) fn load_map(path: Option<&std::path::Path>) -> anyhow::Result<signnav_map::LoadedMap> {
    signnav_map::load(path)
}

/// The place names of `--map FILE`, or none without one.
#[cfg_attr(not(any(feature = "onnx", feature = "vlm")), allow(dead_code))] // for the readers
pub(crate) fn map_place_names(path: Option<&std::path::Path>) -> anyhow::Result<Vec<String>> {
    match path {
        Some(p) => Ok(load_map(Some(p))?.plan.place_names()),
        None => Ok(Vec::new()),
    }
}

pub(crate) mod signnav_map {
    use super::BadInput;

    use signnav::floorplan::{parse_floor_plan, FloorPlan, DEFAULT_MAP_GEOJSON};
    use std::path::Path;

    pub struct LoadedMap {
        pub plan: FloorPlan,
        /// How the user named it (for messages and reports).
        pub label: String,
    }

    pub fn load(path: Option<&Path>) -> anyhow::Result<LoadedMap> {
        match path {
            None => {
                let plan = parse_floor_plan(DEFAULT_MAP_GEOJSON, "hospital")
                    .map_err(|e| BadInput(format!("embedded map: {e}")))?;
                Ok(LoadedMap {
                    plan,
                    label: "maps/hospital.geojson (embedded)".into(),
                })
            }
            Some(p) => {
                let plan = FloorPlan::load(p).map_err(|e| BadInput(e.to_string()))?;
                Ok(LoadedMap {
                    plan,
                    label: p.display().to_string(),
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Cli;
    use clap::CommandFactory;

    /// clap's own consistency checks on every subcommand (conflicting short flags, defaults
    /// that are not possible values, flattened groups naming one flag twice...).
    #[test]
    fn verify_cli() {
        Cli::command().debug_assert();
    }

    /// An option this build left out is refused naming the feature and how to build it in.
    #[test]
    fn an_option_left_out_of_the_build_is_refused_with_its_feature() {
        assert!(super::refuse_unbuilt("--render", "plots", true).is_ok());
        let refused = super::refuse_unbuilt("--render", "plots", false).unwrap_err();
        assert!(
            refused.0.starts_with("--render needs the `plots` feature"),
            "{refused}"
        );
        assert!(refused.0.contains("--features plots"), "{refused}");
        let Err(said) = super::not_built("ocr", "onnx") else {
            panic!("not_built said Ok")
        };
        let said = said.to_string();
        assert!(
            said.contains("signnav ocr") && said.contains("--features onnx"),
            "{said}"
        );
    }

    /// Every number a flag takes is checked as it is parsed: a parser that takes numbers
    /// ("0.5" or "1") and refuses words takes neither NaN nor an infinity, and negative
    /// numbers reach it as values.
    #[test]
    fn numeric_flags_refuse_nan_and_infinity_and_take_negative_numbers() {
        fn walk(cmd: &clap::Command, path: &[String], lax: &mut Vec<String>) {
            for arg in cmd.get_arguments() {
                let Some(long) = arg.get_long() else { continue };
                if !arg.get_action().takes_values() {
                    continue;
                }
                // Taken when parsing gets past the value (other errors come later).
                let parses = |v: &str| {
                    let mut argv = vec!["signnav".to_string()];
                    argv.extend(path.iter().cloned());
                    argv.extend([format!("--{long}"), v.to_string()]);
                    match super::command().try_get_matches_from(argv) {
                        Ok(_) => true,
                        Err(e) => !matches!(
                            e.kind(),
                            clap::error::ErrorKind::InvalidValue
                                | clap::error::ErrorKind::ValueValidation
                                | clap::error::ErrorKind::UnknownArgument
                        ),
                    }
                };
                let numeric = (parses("0.5") || parses("1")) && !parses("abc");
                if numeric {
                    for bad in ["NaN", "inf", "-inf", "1e999"] {
                        if parses(bad) {
                            lax.push(format!("signnav {} --{long} takes {bad}", path.join(" ")));
                        }
                    }
                }
            }
            for sub in cmd.get_subcommands() {
                let mut deeper = path.to_vec();
                deeper.push(sub.get_name().to_string());
                walk(sub, &deeper, lax);
            }
        }
        let mut lax = Vec::new();
        walk(&super::command(), &[], &mut lax);
        assert!(
            lax.is_empty(),
            "numbers taken unchecked:\n{}",
            lax.join("\n")
        );
        let negative =
            super::command().try_get_matches_from(["signnav", "mission", "--heading-deg", "-90"]);
        assert!(negative.is_ok(), "{negative:?}");
    }

    /// Error lines quoting something huge are cut; short ones are left as they are.
    #[test]
    fn long_error_lines_are_cut() {
        let long = format!(
            "error: no place named {}\nhint: map places\n",
            "x".repeat(100_000)
        );
        let cut = super::capped(&long);
        assert!(cut.len() < 500, "{}", cut.len());
        assert!(cut.contains("... (100022 characters)"), "{cut}");
        assert!(cut.ends_with("hint: map places\n"), "{cut}");
        assert_eq!(super::capped("error: short\n"), "error: short\n");
    }

    /// Every flag and positional of every subcommand says what it is for.
    #[test]
    fn every_argument_of_every_subcommand_has_help() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for arg in cmd.get_arguments() {
                let id = arg.get_id().as_str();
                if id == "help" || id == "version" {
                    continue;
                }
                let said = arg
                    .get_help()
                    .or(arg.get_long_help())
                    .is_some_and(|h| !h.to_string().trim().is_empty());
                if !said {
                    missing.push(format!("{path} --{id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                if sub.get_name() == "help" {
                    continue;
                }
                if sub.get_about().is_none() {
                    missing.push(format!("{path} {} (no about)", sub.get_name()));
                }
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut missing = Vec::new();
        walk(&Cli::command(), "signnav", &mut missing);
        assert!(missing.is_empty(), "no help for:\n{}", missing.join("\n"));
    }
}
