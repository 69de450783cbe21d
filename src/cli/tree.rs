//! `signnav tree show`.

use crate::cli::stdout::out;

use super::{BadInput, Outcome};
use clap::Subcommand;
use signnav::bt::{default_tree, load_tree_file, to_dot};
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum TreeCommand {
    /// Print a tree as Graphviz DOT (pipe into `dot -Tsvg`).
    Show {
        /// Tree file (JSON); default: the embedded default tree.
        #[arg(long)]
        tree: Option<PathBuf>,
    },
}

pub fn run(cmd: TreeCommand) -> anyhow::Result<Outcome> {
    match cmd {
        TreeCommand::Show { tree } => {
            let t = match tree {
                Some(path) => load_tree_file(&path).map_err(|e| BadInput(e.to_string()))?,
                None => default_tree(),
            };
            out!("{}", to_dot(&t))?;
            Ok(Outcome::Success)
        }
    }
}
