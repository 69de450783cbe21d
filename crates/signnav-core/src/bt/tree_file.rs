//! Trees as data: bonsai-bt's `Behavior<Action>` in JSON, validated before `BT::new`
//! (which panics on empty composites), and exported as Graphviz DOT.

use super::{Action, Behavior};
use std::fmt::Write as _;
use std::path::Path;

/// The default mission tree, embedded so `signnav mission` needs no files.
pub const DEFAULT_TREE_JSON: &str = include_str!("../../../../trees/default.json");

#[derive(Debug, thiserror::Error)]
pub enum TreeError {
    #[error("cannot read tree file {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("tree {name} is not a valid behaviour tree: {source} (actions are: {})", Action::ALL.map(Action::name).join(", "))]
    Parse {
        name: String,
        #[source]
        source: serde_json::Error,
    },
    #[error("tree {name} is invalid:\n{}", problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid { name: String, problems: Vec<String> },
}

pub fn default_tree() -> Behavior<Action> {
    // The embedded tree is tested; failing here is a build defect, not user input.
    parse_tree(DEFAULT_TREE_JSON, "trees/default.json")
        .unwrap_or_else(|e| panic!("embedded default tree: {e}"))
}

pub fn load_tree_file(path: &Path) -> Result<Behavior<Action>, TreeError> {
    let text = crate::input_file::read_to_string(path, crate::input_file::MAX_TEXT_FILE_BYTES)
        .map_err(|source| TreeError::Io {
            path: path.display().to_string(),
            source,
        })?;
    parse_tree(&text, &path.display().to_string())
}

/// Parses and validates a tree.
pub fn parse_tree(text: &str, name: &str) -> Result<Behavior<Action>, TreeError> {
    let tree: Behavior<Action> = serde_json::from_str(text).map_err(|source| TreeError::Parse {
        name: name.to_string(),
        source,
    })?;
    validate_tree(&tree).map_err(|problems| TreeError::Invalid {
        name: name.to_string(),
        problems,
    })?;
    Ok(tree)
}

/// Every reason `BT::new` would panic or the tree could not run, with its path.
pub fn validate_tree(tree: &Behavior<Action>) -> Result<(), Vec<String>> {
    let mut problems = Vec::new();
    walk(tree, "root", &mut problems);
    if problems.is_empty() {
        Ok(())
    } else {
        Err(problems)
    }
}

/// The shortest `Wait` or `Timeout` a tree may hold. A zero-time wait completes without
/// consuming time, so a loop around it spins inside one tick without calling any action
/// (bonsai-bt loops `While` bodies within a tick): it would never end. A tenth of a
/// 10 Hz tick bounds such a loop to ten turns per tick.
pub(super) const MIN_WAIT_S: f64 = 0.01;
/// The longest (a day): a longer wait is a typo, and huge values overflow durations.
pub(super) const MAX_WAIT_S: f64 = 86_400.0;

fn walk(b: &Behavior<Action>, path: &str, problems: &mut Vec<String>) {
    let mut time = |t: f64, what: &str| {
        if !(t.is_finite() && (MIN_WAIT_S..=MAX_WAIT_S).contains(&t)) {
            problems.push(format!(
                "{path}: {what} time must be a number of seconds from {MIN_WAIT_S} to \
                 {MAX_WAIT_S}, found {t}"
            ));
        }
    };
    match b {
        Behavior::Wait(t) => time(*t, "Wait"),
        Behavior::Timeout(t, child) => {
            time(*t, "Timeout");
            walk(child, &format!("{path}.Timeout"), problems);
        }
        Behavior::WaitForever | Behavior::Action(_) => {}
        Behavior::Invert(c) => walk(c, &format!("{path}.Invert"), problems),
        Behavior::AlwaysSucceed(c) => walk(c, &format!("{path}.AlwaysSucceed"), problems),
        Behavior::If(c, s, f) => {
            walk(c, &format!("{path}.If.condition"), problems);
            walk(s, &format!("{path}.If.then"), problems);
            walk(f, &format!("{path}.If.else"), problems);
        }
        Behavior::While(c, body) | Behavior::WhileAll(c, body) => {
            let kind = if matches!(b, Behavior::While(..)) {
                "While"
            } else {
                "WhileAll"
            };
            walk(c, &format!("{path}.{kind}.condition"), problems);
            composite(body, &format!("{path}.{kind}.body"), problems);
        }
        Behavior::Sequence(cs) | Behavior::MemorylessSequence(cs) => {
            composite(cs, &format!("{path}.Sequence"), problems)
        }
        Behavior::Select(cs) | Behavior::MemorylessSelector(cs) => {
            composite(cs, &format!("{path}.Select"), problems)
        }
        Behavior::WhenAll(cs) => composite(cs, &format!("{path}.WhenAll"), problems),
        Behavior::WhenAny(cs) => composite(cs, &format!("{path}.WhenAny"), problems),
        Behavior::After(cs) => composite(cs, &format!("{path}.After"), problems),
        Behavior::Race(cs) => composite(cs, &format!("{path}.Race"), problems),
    }
}

fn composite(children: &[Behavior<Action>], path: &str, problems: &mut Vec<String>) {
    if children.is_empty() {
        problems.push(format!("{path} has no children"));
    }
    for (i, c) in children.iter().enumerate() {
        walk(c, &format!("{path}[{i}]"), problems);
    }
}

/// Graphviz DOT of a tree: composites as boxes, actions as ellipses, motion actions bold.
pub fn to_dot(tree: &Behavior<Action>) -> String {
    let mut out =
        String::from("digraph behavior_tree {\n  rankdir=TB;\n  node [fontname=\"Helvetica\"];\n");
    let mut ids = DotIds::default();
    dot_node(tree, None, "", &mut ids, &mut out);
    out.push_str("}\n");
    out
}

/// Node ids of the DOT graph, and the action numbers the tick log uses (actions counted
/// in the same preorder as `TreeRunner` numbers them).
#[derive(Default)]
struct DotIds {
    next_node: usize,
    next_action: u32,
}

fn dot_node(
    b: &Behavior<Action>,
    parent: Option<usize>,
    edge_label: &str,
    ids: &mut DotIds,
    out: &mut String,
) {
    let id = ids.next_node;
    ids.next_node += 1;
    let (label, shape, children): (String, &str, Vec<(&Behavior<Action>, &str)>) = match b {
        Behavior::Action(a) => (
            {
                let n = ids.next_action;
                ids.next_action += 1;
                format!("#{n} {}", a.name())
            },
            if a.is_motion() {
                "ellipse\", style=\"bold"
            } else {
                "ellipse"
            },
            vec![],
        ),
        Behavior::Wait(t) => (format!("Wait {t} s"), "ellipse", vec![]),
        Behavior::WaitForever => ("WaitForever".into(), "ellipse", vec![]),
        Behavior::Invert(c) => ("Invert".into(), "diamond", vec![(c, "")]),
        Behavior::AlwaysSucceed(c) => ("AlwaysSucceed".into(), "diamond", vec![(c, "")]),
        Behavior::Timeout(t, c) => (format!("Timeout {t} s"), "diamond", vec![(c, "")]),
        Behavior::If(c, s, f) => (
            "If".into(),
            "box",
            vec![(c, "condition"), (s, "then"), (f, "else")],
        ),
        Behavior::While(c, body) | Behavior::WhileAll(c, body) => {
            let mut v = vec![(&**c, "condition")];
            v.extend(body.iter().map(|x| (x, "")));
            (
                if matches!(b, Behavior::While(..)) {
                    "While"
                } else {
                    "WhileAll"
                }
                .into(),
                "box",
                v,
            )
        }
        Behavior::Sequence(cs) => (
            "Sequence".into(),
            "box",
            cs.iter().map(|x| (x, "")).collect(),
        ),
        Behavior::MemorylessSequence(cs) => (
            "Sequence (reactive)".into(),
            "box",
            cs.iter().map(|x| (x, "")).collect(),
        ),
        Behavior::Select(cs) => ("Select".into(), "box", cs.iter().map(|x| (x, "")).collect()),
        Behavior::MemorylessSelector(cs) => (
            "Select (reactive)".into(),
            "box",
            cs.iter().map(|x| (x, "")).collect(),
        ),
        Behavior::WhenAll(cs) => (
            "WhenAll".into(),
            "box",
            cs.iter().map(|x| (x, "")).collect(),
        ),
        Behavior::WhenAny(cs) => (
            "WhenAny".into(),
            "box",
            cs.iter().map(|x| (x, "")).collect(),
        ),
        Behavior::After(cs) => ("After".into(), "box", cs.iter().map(|x| (x, "")).collect()),
        Behavior::Race(cs) => ("Race".into(), "box", cs.iter().map(|x| (x, "")).collect()),
    };
    let _ = writeln!(out, "  n{id} [label=\"{label}\", shape=\"{shape}\"];");
    if let Some(p) = parent {
        if edge_label.is_empty() {
            let _ = writeln!(out, "  n{p} -> n{id};");
        } else {
            let _ = writeln!(out, "  n{p} -> n{id} [label=\"{edge_label}\"];");
        }
    }
    for (c, l) in children {
        dot_node(c, Some(id), l, ids, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_tree_is_valid_and_round_trips() {
        let t = default_tree();
        let json = serde_json::to_string(&t).unwrap();
        assert_eq!(parse_tree(&json, "x").unwrap(), t);
        let dot = to_dot(&t);
        assert!(
            dot.starts_with("digraph")
                && dot.contains("ServoToSign")
                && dot.contains("Timeout 20 s")
        );
    }

    #[test]
    fn empty_composites_and_unknown_actions_are_clear_errors() {
        let err = parse_tree(
            r#"{"Sequence": [{"Select": []}, {"While": [{"Action": "AtGoal"}, []]}]}"#,
            "t",
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(
            msg.contains("root.Sequence[0].Select has no children"),
            "{msg}"
        );
        assert!(
            msg.contains("root.Sequence[1].While.body has no children"),
            "{msg}"
        );
        let err = parse_tree(r#"{"Action": "Fly"}"#, "t")
            .unwrap_err()
            .to_string();
        assert!(err.contains("Fly") && err.contains("FollowGoal"), "{err}");
        let err = parse_tree(r#"{"Timeout": [-1.0, {"Action": "AtGoal"}]}"#, "t")
            .unwrap_err()
            .to_string();
        assert!(err.contains("Timeout time"), "{err}");
    }
}
