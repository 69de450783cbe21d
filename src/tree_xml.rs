//! Trees as BehaviorTree.CPP v4 XML, both ways: `tree show --format btcpp` writes a tree
//! Groot 2 opens, and every `--tree FILE.xml` loads one back into the same tree.
//!
//! The mapping (docs/FORMATS.md section 10): bonsai-bt's nodes that BT.CPP has under its
//! own name are written as those (`Sequence`, `ReactiveSequence` for a memoryless one,
//! `Fallback`, `ReactiveFallback`, `Inverter`, `ForceSuccess`, `Timeout msec`, `Sleep
//! msec`, `IfThenElse`); the rest keep bonsai's name as custom nodes the file's
//! `TreeNodesModel` declares (`While` and `WhileAll`: the condition first, then the body;
//! `WhenAll`, `WhenAny`, `After`, `Race`; `WaitForever`), as do signnav's actions
//! (conditions that answer at once as `Condition`, the rest as `Action`). Times are whole
//! milliseconds, as BT.CPP's ports are. Reading accepts `<SubTree ID>` references to other
//! trees in the file (inlined; a cycle is refused) and refuses any node it does not know
//! with its path, as a JSON tree's unknown action is.

use crate::bt::{validate_tree, Action, Behavior};
use quick_xml::events::{BytesStart, Event};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, thiserror::Error)]
pub enum TreeXmlError {
    #[error("cannot read tree file {path}: {source}")]
    Io {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("tree {name} is not BehaviorTree.CPP XML: {message}")]
    Xml { name: String, message: String },
    #[error("tree {name} is invalid:\n{}", problems.iter().map(|p| format!("  - {p}")).collect::<Vec<_>>().join("\n"))]
    Invalid { name: String, problems: Vec<String> },
    #[error(transparent)]
    Json(#[from] crate::bt::TreeError),
}

/// The most elements, and the deepest nesting, a tree file may have.
const MAX_ELEMENTS: usize = 100_000;
const MAX_DEPTH: usize = 256;
/// SubTrees inlined at most this deep (a cycle is refused before that).
const MAX_SUBTREE_DEPTH: usize = 32;

/// The custom control nodes (bonsai-bt's, without a BT.CPP namesake).
const CUSTOM_CONTROLS: [&str; 6] = ["While", "WhileAll", "WhenAll", "WhenAny", "After", "Race"];

/// Conditions answer at once (Success or Failure); BT.CPP conditions never run.
fn is_condition(action: Action) -> bool {
    matches!(action, Action::AtGoal | Action::SignTriggered)
}

/// Loads a tree file: BehaviorTree.CPP XML where the name ends in `.xml` or the text
/// begins with `<`, signnav's JSON otherwise.
pub fn load_tree(path: &Path) -> Result<Behavior<Action>, TreeXmlError> {
    let text = crate::input_file::read_to_string(path, crate::input_file::MAX_TEXT_FILE_BYTES)
        .map_err(|source| TreeXmlError::Io {
            path: path.display().to_string(),
            source,
        })?;
    let name = path.display().to_string();
    let xml = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
        || text.trim_start().starts_with('<');
    if xml {
        parse_btcpp_xml(&text, &name)
    } else {
        Ok(crate::bt::parse_tree(&text, &name)?)
    }
}

/// The tree as BehaviorTree.CPP v4 XML, with the model of every node it may use.
pub fn to_btcpp_xml(tree: &Behavior<Action>) -> String {
    let mut out = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <root BTCPP_format=\"4\" main_tree_to_execute=\"MainTree\">\n  \
         <BehaviorTree ID=\"MainTree\">\n",
    );
    write_node(tree, 2, &mut out);
    out.push_str("  </BehaviorTree>\n  <TreeNodesModel>\n");
    for action in Action::ALL {
        let kind = if is_condition(action) {
            "Condition"
        } else {
            "Action"
        };
        let _ = writeln!(out, "    <{kind} ID=\"{}\"/>", action.name());
    }
    let _ = writeln!(out, "    <Action ID=\"WaitForever\"/>");
    for control in CUSTOM_CONTROLS {
        let _ = writeln!(out, "    <Control ID=\"{control}\"/>");
    }
    out.push_str("  </TreeNodesModel>\n</root>\n");
    out
}

fn msec(t_s: f64) -> u64 {
    (t_s * 1000.0).round().max(0.0) as u64
}

fn write_node(b: &Behavior<Action>, depth: usize, out: &mut String) {
    let pad = "  ".repeat(depth);
    let (tag, attrs, children): (&str, String, Vec<&Behavior<Action>>) = match b {
        Behavior::Action(a) => {
            let _ = writeln!(out, "{pad}<{}/>", a.name());
            return;
        }
        Behavior::Wait(t) => {
            let _ = writeln!(out, "{pad}<Sleep msec=\"{}\"/>", msec(*t));
            return;
        }
        Behavior::WaitForever => {
            let _ = writeln!(out, "{pad}<WaitForever/>");
            return;
        }
        Behavior::Invert(c) => ("Inverter", String::new(), vec![c]),
        Behavior::AlwaysSucceed(c) => ("ForceSuccess", String::new(), vec![c]),
        Behavior::Timeout(t, c) => ("Timeout", format!(" msec=\"{}\"", msec(*t)), vec![c]),
        Behavior::If(c, s, f) => ("IfThenElse", String::new(), vec![c, s, f]),
        Behavior::While(c, body) | Behavior::WhileAll(c, body) => {
            let tag = if matches!(b, Behavior::While(..)) {
                "While"
            } else {
                "WhileAll"
            };
            (
                tag,
                String::new(),
                std::iter::once(&**c).chain(body).collect(),
            )
        }
        Behavior::Sequence(cs) => ("Sequence", String::new(), cs.iter().collect()),
        Behavior::MemorylessSequence(cs) => {
            ("ReactiveSequence", String::new(), cs.iter().collect())
        }
        Behavior::Select(cs) => ("Fallback", String::new(), cs.iter().collect()),
        Behavior::MemorylessSelector(cs) => {
            ("ReactiveFallback", String::new(), cs.iter().collect())
        }
        Behavior::WhenAll(cs) => ("WhenAll", String::new(), cs.iter().collect()),
        Behavior::WhenAny(cs) => ("WhenAny", String::new(), cs.iter().collect()),
        Behavior::After(cs) => ("After", String::new(), cs.iter().collect()),
        Behavior::Race(cs) => ("Race", String::new(), cs.iter().collect()),
    };
    let _ = writeln!(out, "{pad}<{tag}{attrs}>");
    for c in children {
        write_node(c, depth + 1, out);
    }
    let _ = writeln!(out, "{pad}</{tag}>");
}

/// One XML element: its name, attributes and child elements (text is ignored).
#[derive(Debug, Default)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }
}

fn element_of(e: &BytesStart<'_>) -> Result<Element, String> {
    let mut attrs = Vec::new();
    for attr in e.attributes() {
        let attr = attr.map_err(|e| format!("attribute: {e}"))?;
        let value = attr
            .unescape_value()
            .map_err(|e| format!("attribute value: {e}"))?;
        attrs.push((
            String::from_utf8_lossy(attr.key.as_ref()).into_owned(),
            value.into_owned(),
        ));
        if attrs.len() > 64 {
            return Err("more than 64 attributes on one element".into());
        }
    }
    Ok(Element {
        name: String::from_utf8_lossy(e.name().as_ref()).into_owned(),
        attrs,
        children: Vec::new(),
    })
}

/// The document's root element, nesting and size bounded.
fn parse_document(text: &str) -> Result<Element, String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack: Vec<Element> = Vec::new();
    let mut root = None;
    let mut elements = 0usize;
    loop {
        let position = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("at byte {position}: {e}"))?;
        let (element, open) = match event {
            Event::Eof => break,
            Event::Start(e) => (element_of(&e)?, true),
            Event::Empty(e) => (element_of(&e)?, false),
            Event::End(_) => {
                let Some(done) = stack.pop() else {
                    return Err(format!(
                        "at byte {position}: a closing tag with nothing open"
                    ));
                };
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => root = Some(done),
                }
                continue;
            }
            _ => continue,
        };
        elements += 1;
        if elements > MAX_ELEMENTS {
            return Err(format!("more than {MAX_ELEMENTS} elements"));
        }
        if root.is_some() {
            return Err(format!(
                "at byte {position}: a second root element <{}>",
                element.name
            ));
        }
        if open {
            if stack.len() >= MAX_DEPTH {
                return Err(format!("elements nested more than {MAX_DEPTH} deep"));
            }
            stack.push(element);
        } else {
            match stack.last_mut() {
                Some(parent) => parent.children.push(element),
                None => root = Some(element),
            }
        }
    }
    if let Some(open) = stack.last() {
        return Err(format!("<{}> is never closed", open.name));
    }
    root.ok_or_else(|| "no root element".into())
}

/// Parses BehaviorTree.CPP v4 XML (its main tree) and validates the tree.
pub fn parse_btcpp_xml(text: &str, name: &str) -> Result<Behavior<Action>, TreeXmlError> {
    let xml_error = |message: String| TreeXmlError::Xml {
        name: name.to_string(),
        message,
    };
    let root = parse_document(text).map_err(xml_error)?;
    if root.name != "root" {
        return Err(xml_error(format!(
            "the root element is <{}>, not <root>",
            root.name
        )));
    }
    if let Some(format) = root.attr("BTCPP_format") {
        if format != "4" {
            return Err(xml_error(format!(
                "BTCPP_format=\"{format}\": only version 4 is read"
            )));
        }
    }
    let trees: BTreeMap<&str, &Element> = root
        .children
        .iter()
        .filter(|c| c.name == "BehaviorTree")
        .map(|c| (c.attr("ID").unwrap_or(""), c))
        .collect();
    let main = match root.attr("main_tree_to_execute") {
        Some(id) => *trees.get(id).ok_or_else(|| {
            xml_error(format!(
                "main_tree_to_execute=\"{id}\": no <BehaviorTree ID=\"{id}\">"
            ))
        })?,
        None if trees.len() == 1 => trees.values().next().copied().unwrap_or(&root),
        None => {
            return Err(xml_error(format!(
                "{} trees and no main_tree_to_execute to say which runs",
                trees.len()
            )))
        }
    };
    let mut problems = Vec::new();
    let path = format!("BehaviorTree[{}]", main.attr("ID").unwrap_or(""));
    let tree = match main.children.as_slice() {
        [only] => convert(only, &path, &trees, &mut Vec::new(), &mut problems),
        other => {
            problems.push(format!("{path} holds {} nodes, not one", other.len()));
            None
        }
    };
    match tree {
        Some(tree) if problems.is_empty() => {
            validate_tree(&tree).map_err(|problems| TreeXmlError::Invalid {
                name: name.to_string(),
                problems,
            })?;
            Ok(tree)
        }
        _ => Err(TreeXmlError::Invalid {
            name: name.to_string(),
            problems,
        }),
    }
}

/// A time port in milliseconds (`msec`), as seconds.
fn seconds(e: &Element, path: &str, problems: &mut Vec<String>) -> Option<f64> {
    let Some(text) = e.attr("msec") else {
        problems.push(format!("{path}: <{}> needs msec=\"...\"", e.name));
        return None;
    };
    match text.trim().parse::<u64>() {
        Ok(ms) => Some(ms as f64 / 1000.0),
        Err(_) => {
            problems.push(format!(
                "{path}: msec=\"{text}\" is not a whole number of milliseconds"
            ));
            None
        }
    }
}

fn convert(
    e: &Element,
    path: &str,
    trees: &BTreeMap<&str, &Element>,
    subtrees: &mut Vec<String>,
    problems: &mut Vec<String>,
) -> Option<Behavior<Action>> {
    let path = format!("{path}.{}", e.name);
    let mut kids = |problems: &mut Vec<String>| -> Option<Vec<Behavior<Action>>> {
        let mut out = Vec::new();
        for (i, c) in e.children.iter().enumerate() {
            out.push(convert(
                c,
                &format!("{path}[{i}]"),
                trees,
                subtrees,
                problems,
            )?);
        }
        Some(out)
    };
    let one = |kids: Option<Vec<Behavior<Action>>>, problems: &mut Vec<String>| {
        let mut kids = kids?;
        if kids.len() != 1 {
            problems.push(format!("{path} takes one child, found {}", kids.len()));
            return None;
        }
        kids.pop().map(Box::new)
    };
    let node = match e.name.as_str() {
        "Sequence" | "SequenceWithMemory" => Behavior::Sequence(kids(problems)?),
        "ReactiveSequence" => Behavior::MemorylessSequence(kids(problems)?),
        "Fallback" => Behavior::Select(kids(problems)?),
        "ReactiveFallback" => Behavior::MemorylessSelector(kids(problems)?),
        "WhenAll" => Behavior::WhenAll(kids(problems)?),
        "WhenAny" => Behavior::WhenAny(kids(problems)?),
        "After" => Behavior::After(kids(problems)?),
        "Race" => Behavior::Race(kids(problems)?),
        "Inverter" => Behavior::Invert(one(kids(problems), problems)?),
        "ForceSuccess" => Behavior::AlwaysSucceed(one(kids(problems), problems)?),
        "Timeout" => {
            let t = seconds(e, &path, problems);
            let child = one(kids(problems), problems)?;
            Behavior::Timeout(t?, child)
        }
        "Sleep" => Behavior::Wait(seconds(e, &path, problems)?),
        "WaitForever" => Behavior::WaitForever,
        "IfThenElse" => {
            let mut k = kids(problems)?;
            if k.len() != 3 {
                problems.push(format!(
                    "{path} takes three children (condition, then, else), found {}",
                    k.len()
                ));
                return None;
            }
            let (f, s, c) = (k.pop()?, k.pop()?, k.pop()?);
            Behavior::If(Box::new(c), Box::new(s), Box::new(f))
        }
        "While" | "WhileAll" => {
            let mut k = kids(problems)?;
            if k.is_empty() {
                problems.push(format!("{path} needs a condition and a body"));
                return None;
            }
            let condition = Box::new(k.remove(0));
            if e.name == "While" {
                Behavior::While(condition, k)
            } else {
                Behavior::WhileAll(condition, k)
            }
        }
        "SubTree" => {
            let id = e.attr("ID").unwrap_or("");
            let Some(tree) = trees.get(id) else {
                problems.push(format!("{path}: no <BehaviorTree ID=\"{id}\"> in the file"));
                return None;
            };
            if subtrees.iter().any(|s| s == id) || subtrees.len() >= MAX_SUBTREE_DEPTH {
                problems.push(format!("{path}: SubTree \"{id}\" includes itself"));
                return None;
            }
            let [only] = tree.children.as_slice() else {
                problems.push(format!(
                    "BehaviorTree[{id}] holds {} nodes, not one",
                    tree.children.len()
                ));
                return None;
            };
            subtrees.push(id.to_string());
            let inner = convert(only, &format!("{path}[{id}]"), trees, subtrees, problems);
            subtrees.pop();
            inner?
        }
        name => match Action::ALL.into_iter().find(|a| a.name() == name) {
            Some(action) => {
                if !e.children.is_empty() {
                    problems.push(format!("{path}: an action has no children"));
                    return None;
                }
                Behavior::Action(action)
            }
            None => {
                problems.push(format!(
                    "{path}: unknown node <{name}> (nodes: Sequence, ReactiveSequence, Fallback, \
                     ReactiveFallback, Inverter, ForceSuccess, Timeout, Sleep, IfThenElse, \
                     SubTree, WaitForever, {}; actions: {})",
                    CUSTOM_CONTROLS.join(", "),
                    Action::ALL.map(Action::name).join(", ")
                ));
                return None;
            }
        },
    };
    Some(node)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bt::default_tree;

    #[test]
    fn the_default_tree_round_trips() {
        let tree = default_tree();
        let xml = to_btcpp_xml(&tree);
        assert!(xml.contains("<Timeout msec=\"20000\">"), "{xml}");
        assert!(xml.contains("<Condition ID=\"SignTriggered\"/>"));
        assert_eq!(parse_btcpp_xml(&xml, "t").unwrap(), tree);
    }

    #[test]
    fn every_kind_of_node_round_trips() {
        let a = |x| Behavior::Action(x);
        let tree = Behavior::Sequence(vec![
            Behavior::MemorylessSequence(vec![a(Action::AtGoal)]),
            Behavior::MemorylessSelector(vec![a(Action::ChooseGoal), Behavior::Wait(0.25)]),
            Behavior::If(
                Box::new(a(Action::SignTriggered)),
                Box::new(Behavior::Invert(Box::new(a(Action::ParseSign)))),
                Box::new(Behavior::WaitForever),
            ),
            Behavior::WhileAll(
                Box::new(a(Action::WatchForSigns)),
                vec![a(Action::FollowGoal)],
            ),
            Behavior::WhenAll(vec![a(Action::UpdateMap)]),
            Behavior::WhenAny(vec![a(Action::UpdateMap)]),
            Behavior::After(vec![a(Action::UpdateMap)]),
            Behavior::Race(vec![a(Action::DetectSign)]),
            a(Action::DeclareArrival),
        ]);
        assert_eq!(parse_btcpp_xml(&to_btcpp_xml(&tree), "t").unwrap(), tree);
    }

    #[test]
    fn unknown_nodes_and_bad_ports_are_refused_with_their_path() {
        let doc = |body: &str| {
            format!("<root BTCPP_format=\"4\"><BehaviorTree ID=\"M\">{body}</BehaviorTree></root>")
        };
        let err = parse_btcpp_xml(&doc("<Sequence><ChooseGoal/><Fly/></Sequence>"), "t")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("BehaviorTree[M].Sequence[1].Fly: unknown node <Fly>"),
            "{err}"
        );
        let err = parse_btcpp_xml(&doc("<Timeout msec=\"x\"><ChooseGoal/></Timeout>"), "t")
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a whole number of milliseconds"), "{err}");
        let err = parse_btcpp_xml(&doc("<Sequence/>"), "t")
            .unwrap_err()
            .to_string();
        assert!(err.contains("has no children"), "{err}");
        let err = parse_btcpp_xml(&doc("<SubTree ID=\"M\"/>"), "t")
            .unwrap_err()
            .to_string();
        assert!(err.contains("includes itself"), "{err}");
        let err = parse_btcpp_xml("<root><BehaviorTree", "t")
            .unwrap_err()
            .to_string();
        assert!(err.contains("not BehaviorTree.CPP XML"), "{err}");
    }

    #[test]
    fn subtrees_are_inlined() {
        let xml = "<root BTCPP_format=\"4\" main_tree_to_execute=\"Main\">\
            <BehaviorTree ID=\"Main\"><Sequence><SubTree ID=\"Look\"/><DeclareArrival/></Sequence></BehaviorTree>\
            <BehaviorTree ID=\"Look\"><Fallback><SignTriggered/><ChooseGoal/></Fallback></BehaviorTree></root>";
        let tree = parse_btcpp_xml(xml, "t").unwrap();
        assert_eq!(
            tree,
            Behavior::Sequence(vec![
                Behavior::Select(vec![
                    Behavior::Action(Action::SignTriggered),
                    Behavior::Action(Action::ChooseGoal)
                ]),
                Behavior::Action(Action::DeclareArrival)
            ])
        );
    }
}
