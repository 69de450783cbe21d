//! `signnav tree show`.

use crate::cli::stdout::out;

use super::{BadInput, Outcome};
use clap::{Subcommand, ValueEnum};
use signnav::bt::{default_tree, to_dot};
use signnav::tree_xml::{load_tree, to_btcpp_xml};
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum TreeCommand {
    /// Print a tree: as Graphviz DOT (pipe into `dot -Tsvg`), BehaviorTree.CPP v4 XML (for
    /// Groot 2; `--tree FILE.xml` loads it back) or signnav's JSON.
    Show {
        /// Tree file (JSON, or BehaviorTree.CPP XML); default: the embedded default tree.
        #[arg(long)]
        tree: Option<PathBuf>,
        /// What to print.
        #[arg(long, value_enum, default_value_t = TreeFormat::Dot)]
        format: TreeFormat,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TreeFormat {
    /// Graphviz DOT, actions numbered as the tick log numbers them.
    Dot,
    /// BehaviorTree.CPP v4 XML with a TreeNodesModel of signnav's nodes (docs/FORMATS.md
    /// section 10).
    Btcpp,
    /// signnav's JSON (`trees/default.json`'s format).
    Json,
}

pub fn run(cmd: TreeCommand) -> anyhow::Result<Outcome> {
    match cmd {
        TreeCommand::Show { tree, format } => {
            let t = match tree {
                Some(path) => load_tree(&path).map_err(|e| BadInput(e.to_string()))?,
                None => default_tree(),
            };
            let text = match format {
                TreeFormat::Dot => to_dot(&t),
                TreeFormat::Btcpp => to_btcpp_xml(&t),
                TreeFormat::Json => format!("{}\n", serde_json::to_string_pretty(&t)?),
            };
            out!("{text}")?;
            Ok(Outcome::Success)
        }
    }
}
