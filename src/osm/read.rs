//! Reading OpenStreetMap files: XML streamed with quick-xml, PBF with osmpbf, into the
//! elements the importer needs. Every count is bounded ([`ReadLimits`]) and a file that is
//! not OSM is refused.

use super::OsmError;
use quick_xml::events::{BytesStart, Event};
use std::collections::HashMap;
use std::io::BufRead;

/// A tag list, in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tags(pub Vec<(String, String)>);

impl Tags {
    pub fn get(&self, key: &str) -> Option<&str> {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// Whether `key` is there with a value other than `no`.
    pub fn has(&self, key: &str) -> bool {
        self.get(key).is_some_and(|v| v != "no")
    }

    pub fn is(&self, key: &str, value: &str) -> bool {
        self.get(key) == Some(value)
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct OsmNode {
    pub lat: f64,
    pub lon: f64,
    pub tags: Tags,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OsmWay {
    pub id: i64,
    pub refs: Vec<i64>,
    pub tags: Tags,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OsmMember {
    /// `node`, `way` or `relation`.
    pub kind: String,
    pub id: i64,
    pub role: String,
}

#[derive(Clone, Debug, PartialEq)]
pub struct OsmRelation {
    pub id: i64,
    pub members: Vec<OsmMember>,
    pub tags: Tags,
}

/// What a file holds.
#[derive(Clone, Debug, Default)]
pub struct OsmData {
    pub nodes: HashMap<i64, OsmNode>,
    pub ways: Vec<OsmWay>,
    pub relations: Vec<OsmRelation>,
    /// Elements left out while reading, with why (a way over the node limit...).
    pub skipped: Vec<String>,
}

/// Bounds on what one file may hold. OSM's own API allows 2,000 nodes a way and 32,000
/// members a relation; the element counts hold a city district.
#[derive(Clone, Copy, Debug)]
pub struct ReadLimits {
    pub max_nodes: usize,
    pub max_ways: usize,
    pub max_relations: usize,
    pub max_nodes_per_way: usize,
    pub max_members: usize,
    pub max_tags: usize,
    pub max_text_bytes: usize,
}

impl Default for ReadLimits {
    fn default() -> Self {
        ReadLimits {
            max_nodes: 20_000_000,
            max_ways: 4_000_000,
            max_relations: 500_000,
            max_nodes_per_way: 2_000,
            max_members: 32_000,
            max_tags: 1_000,
            max_text_bytes: 4_096,
        }
    }
}

fn over(what: &str, limit: usize) -> OsmError {
    OsmError::TooLarge(format!("more than {limit} {what}"))
}

/// The element being read, until its end tag.
enum Open {
    Node(i64, OsmNode),
    Way(OsmWay),
    Relation(OsmRelation),
    /// Something the importer does not use (`bounds`, `changeset`...).
    Other,
}

/// Reads OSM XML from `input`, calling `progress` with the bytes read every so often.
pub fn read_xml(
    input: impl BufRead,
    limits: &ReadLimits,
    progress: &mut dyn FnMut(u64),
) -> Result<OsmData, OsmError> {
    let mut reader = quick_xml::Reader::from_reader(input);
    let mut buf = Vec::new();
    let mut data = OsmData::default();
    let mut open: Option<Open> = None;
    let mut seen_root = false;
    let mut events: u64 = 0;
    loop {
        let position = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| OsmError::Malformed(format!("XML at byte {position}: {e}")))?;
        events += 1;
        if events % 65_536 == 0 {
            progress(reader.buffer_position());
        }
        match event {
            Event::Eof => break,
            Event::Start(e) | Event::Empty(e) if !seen_root => {
                if e.name().as_ref() != b"osm" {
                    return Err(OsmError::NotOsm(format!(
                        "an XML file whose root is <{}>, not <osm>",
                        String::from_utf8_lossy(e.name().as_ref())
                    )));
                }
                seen_root = true;
            }
            Event::Start(e) => {
                open = Some(start_element(&e, open.take(), &mut data, limits)?);
            }
            Event::Empty(e) => {
                let whole = matches!(e.name().as_ref(), b"node" | b"way" | b"relation");
                let element = start_element(&e, open.take(), &mut data, limits)?;
                // `<node .../>` is a whole element; `<tag/>`, `<nd/>` and `<member/>` are
                // children of the open one, which stays open.
                open = if whole {
                    finish_element(element, &mut data, limits)?
                } else {
                    Some(element)
                };
            }
            Event::End(e) => {
                let name = e.name();
                if matches!(name.as_ref(), b"node" | b"way" | b"relation") {
                    if let Some(element) = open.take() {
                        open = finish_element(element, &mut data, limits)?;
                    }
                }
            }
            Event::Text(_) | Event::CData(_) | Event::Decl(_) | Event::PI(_) => {}
            Event::Comment(_) | Event::DocType(_) => {}
        }
        buf.clear();
    }
    if !seen_root {
        return Err(OsmError::NotOsm("no <osm> element".into()));
    }
    Ok(data)
}

/// The attributes of `e` as (name, value) pairs, each value bounded.
fn attributes(e: &BytesStart<'_>, limits: &ReadLimits) -> Result<Vec<(Vec<u8>, String)>, OsmError> {
    let mut out = Vec::new();
    for attr in e.attributes() {
        let attr = attr.map_err(|e| OsmError::Malformed(format!("XML attribute: {e}")))?;
        let value = attr
            .unescape_value()
            .map_err(|e| OsmError::Malformed(format!("XML attribute value: {e}")))?;
        if value.len() > limits.max_text_bytes {
            return Err(over("bytes in one attribute", limits.max_text_bytes));
        }
        out.push((attr.key.as_ref().to_vec(), value.into_owned()));
        if out.len() > 64 {
            return Err(over("attributes on one element", 64));
        }
    }
    Ok(out)
}

fn attr<'a>(attrs: &'a [(Vec<u8>, String)], key: &[u8]) -> Option<&'a str> {
    attrs
        .iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.as_str())
}

fn id_attr(attrs: &[(Vec<u8>, String)], key: &[u8], what: &str) -> Result<i64, OsmError> {
    attr(attrs, key)
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| {
            OsmError::Malformed(format!(
                "a <{what}> without a whole-number {}",
                String::from_utf8_lossy(key)
            ))
        })
}

fn start_element(
    e: &BytesStart<'_>,
    open: Option<Open>,
    data: &mut OsmData,
    limits: &ReadLimits,
) -> Result<Open, OsmError> {
    let name = e.name();
    let attrs = || attributes(e, limits);
    match (name.as_ref(), open) {
        (b"node", _) => {
            let attrs = attrs()?;
            let id = id_attr(&attrs, b"id", "node")?;
            let coordinate = |key: &[u8], bound: f64| {
                attr(&attrs, key)
                    .and_then(|v| v.trim().parse::<f64>().ok())
                    .filter(|v| v.is_finite() && v.abs() <= bound)
            };
            match (coordinate(b"lat", 90.0), coordinate(b"lon", 180.0)) {
                (Some(lat), Some(lon)) => Ok(Open::Node(
                    id,
                    OsmNode {
                        lat,
                        lon,
                        tags: Tags::default(),
                    },
                )),
                _ => {
                    // A deleted node of an osmChange-like export, or a broken one.
                    if data.skipped.len() < 1_000 {
                        data.skipped
                            .push(format!("node {id}: no valid lat/lon (left out)"));
                    }
                    Ok(Open::Other)
                }
            }
        }
        (b"way", _) => {
            let attrs = attrs()?;
            Ok(Open::Way(OsmWay {
                id: id_attr(&attrs, b"id", "way")?,
                refs: Vec::new(),
                tags: Tags::default(),
            }))
        }
        (b"relation", _) => {
            let attrs = attrs()?;
            Ok(Open::Relation(OsmRelation {
                id: id_attr(&attrs, b"id", "relation")?,
                members: Vec::new(),
                tags: Tags::default(),
            }))
        }
        (b"tag", Some(mut element)) => {
            let attrs = attrs()?;
            let (Some(k), Some(v)) = (attr(&attrs, b"k"), attr(&attrs, b"v")) else {
                return Ok(element);
            };
            let tags = match &mut element {
                Open::Node(_, n) => &mut n.tags,
                Open::Way(w) => &mut w.tags,
                Open::Relation(r) => &mut r.tags,
                Open::Other => return Ok(element),
            };
            if tags.0.len() >= limits.max_tags {
                return Err(over("tags on one element", limits.max_tags));
            }
            tags.0.push((k.to_string(), v.to_string()));
            Ok(element)
        }
        (b"nd", Some(Open::Way(mut way))) => {
            let attrs = attrs()?;
            if way.refs.len() > limits.max_nodes_per_way {
                return Ok(Open::Way(way)); // finish_element drops it and says why
            }
            way.refs.push(id_attr(&attrs, b"ref", "nd")?);
            Ok(Open::Way(way))
        }
        (b"member", Some(Open::Relation(mut relation))) => {
            let attrs = attrs()?;
            if relation.members.len() >= limits.max_members {
                return Err(over("members in one relation", limits.max_members));
            }
            relation.members.push(OsmMember {
                kind: attr(&attrs, b"type").unwrap_or_default().to_string(),
                id: id_attr(&attrs, b"ref", "member")?,
                role: attr(&attrs, b"role").unwrap_or_default().to_string(),
            });
            Ok(Open::Relation(relation))
        }
        (_, Some(element)) => Ok(element),
        (_, None) => Ok(Open::Other),
    }
}

/// Stores a finished element; nothing stays open after it.
fn finish_element(
    element: Open,
    data: &mut OsmData,
    limits: &ReadLimits,
) -> Result<Option<Open>, OsmError> {
    match element {
        Open::Node(id, node) => {
            if data.nodes.len() >= limits.max_nodes {
                return Err(over("nodes", limits.max_nodes));
            }
            data.nodes.insert(id, node);
            Ok(None)
        }
        Open::Way(way) => {
            if data.ways.len() >= limits.max_ways {
                return Err(over("ways", limits.max_ways));
            }
            if way.refs.len() > limits.max_nodes_per_way {
                data.skipped.push(format!(
                    "way {}: more than {} nodes (left out)",
                    way.id, limits.max_nodes_per_way
                ));
            } else {
                data.ways.push(way);
            }
            Ok(None)
        }
        Open::Relation(relation) => {
            if data.relations.len() >= limits.max_relations {
                return Err(over("relations", limits.max_relations));
            }
            data.relations.push(relation);
            Ok(None)
        }
        Open::Other => Ok(None),
    }
}

/// Reads an OSM PBF file. osmpbf decodes blocks with bounded sizes; a panic inside the
/// decoder on a corrupt block (it unwraps some enum values) is caught and reported as a
/// malformed file rather than taking the importer down.
pub fn read_pbf(path: &std::path::Path, limits: &ReadLimits) -> Result<OsmData, OsmError> {
    let path = path.to_path_buf();
    let limits = *limits;
    let outcome = std::panic::catch_unwind(move || read_pbf_inner(&path, &limits));
    match outcome {
        Ok(result) => result,
        Err(_) => Err(OsmError::Malformed(
            "the PBF decoder failed on a corrupt block".into(),
        )),
    }
}

fn read_pbf_inner(path: &std::path::Path, limits: &ReadLimits) -> Result<OsmData, OsmError> {
    use osmpbf::{Element, ElementReader, RelMemberType};
    let reader = ElementReader::from_path(path)
        .map_err(|e| OsmError::NotOsm(format!("not a PBF file: {e}")))?;
    let mut data = OsmData::default();
    let mut failure: Option<OsmError> = None;
    let tags_of = |iter: &mut dyn Iterator<Item = (&str, &str)>| -> Result<Tags, OsmError> {
        let mut tags = Vec::new();
        for (k, v) in iter {
            if tags.len() >= limits.max_tags {
                return Err(over("tags on one element", limits.max_tags));
            }
            tags.push((k.to_string(), v.to_string()));
        }
        Ok(Tags(tags))
    };
    let add_node = |data: &mut OsmData, id: i64, lat: f64, lon: f64, tags: Tags| {
        if data.nodes.len() >= limits.max_nodes {
            return Err(over("nodes", limits.max_nodes));
        }
        if lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0 {
            data.nodes.insert(id, OsmNode { lat, lon, tags });
        }
        Ok(())
    };
    reader
        .for_each(|element| {
            if failure.is_some() {
                return;
            }
            let result = match element {
                Element::Node(n) => tags_of(&mut n.tags())
                    .and_then(|t| add_node(&mut data, n.id(), n.lat(), n.lon(), t)),
                Element::DenseNode(n) => tags_of(&mut n.tags())
                    .and_then(|t| add_node(&mut data, n.id(), n.lat(), n.lon(), t)),
                Element::Way(w) => {
                    let refs: Vec<i64> = w.refs().take(limits.max_nodes_per_way + 1).collect();
                    tags_of(&mut w.tags()).and_then(|tags| {
                        if data.ways.len() >= limits.max_ways {
                            return Err(over("ways", limits.max_ways));
                        }
                        if refs.len() > limits.max_nodes_per_way {
                            data.skipped.push(format!(
                                "way {}: more than {} nodes (left out)",
                                w.id(),
                                limits.max_nodes_per_way
                            ));
                        } else {
                            data.ways.push(OsmWay {
                                id: w.id(),
                                refs,
                                tags,
                            });
                        }
                        Ok(())
                    })
                }
                Element::Relation(r) => tags_of(&mut r.tags()).and_then(|tags| {
                    if data.relations.len() >= limits.max_relations {
                        return Err(over("relations", limits.max_relations));
                    }
                    let mut members = Vec::new();
                    for m in r.members().take(limits.max_members) {
                        let kind = match m.member_type {
                            RelMemberType::Node => "node",
                            RelMemberType::Way => "way",
                            RelMemberType::Relation => "relation",
                        };
                        members.push(OsmMember {
                            kind: kind.to_string(),
                            id: m.member_id,
                            role: m.role().unwrap_or_default().to_string(),
                        });
                    }
                    data.relations.push(OsmRelation {
                        id: r.id(),
                        members,
                        tags,
                    });
                    Ok(())
                }),
            };
            if let Err(e) = result {
                failure = Some(e);
            }
        })
        .map_err(|e| OsmError::Malformed(format!("PBF: {e}")))?;
    match failure {
        Some(e) => Err(e),
        None => Ok(data),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<OsmData, OsmError> {
        read_xml(text.as_bytes(), &ReadLimits::default(), &mut |_| {})
    }

    #[test]
    fn nodes_ways_relations_and_their_tags() {
        let data = read(
            "<?xml version='1.0'?><osm version='0.6'><bounds minlat='1'/>\
             <node id='1' lat='51.0' lon='13.7'><tag k='door' v='hinged'/></node>\
             <node id='2' lat='51.001' lon='13.7'/>\
             <way id='10'><nd ref='1'/><nd ref='2'/><tag k='highway' v='footway'/></way>\
             <relation id='20'><member type='way' ref='10' role='outer'/>\
             <tag k='type' v='multipolygon'/></relation></osm>",
        )
        .unwrap();
        assert_eq!(data.nodes.len(), 2);
        assert!(data.nodes[&1].tags.is("door", "hinged"));
        assert!(data.nodes[&2].tags.0.is_empty());
        assert_eq!(data.ways[0].refs, [1, 2]);
        assert!(data.ways[0].tags.is("highway", "footway"));
        assert_eq!(data.relations[0].members[0].role, "outer");
        assert!(data.relations[0].tags.is("type", "multipolygon"));
    }

    #[test]
    fn what_is_not_osm_is_refused() {
        assert!(matches!(
            read("<html><body/></html>"),
            Err(OsmError::NotOsm(_))
        ));
        assert!(matches!(read(""), Err(OsmError::NotOsm(_))));
        assert!(matches!(read("just text"), Err(OsmError::NotOsm(_))));
        assert!(read("<osm><node id='x' lat='1' lon='2'/></osm>").is_err());
    }

    #[test]
    fn bounds_hold() {
        let limits = ReadLimits {
            max_nodes: 1,
            ..ReadLimits::default()
        };
        let text = "<osm><node id='1' lat='1' lon='1'/><node id='2' lat='1' lon='1'/></osm>";
        let result = read_xml(text.as_bytes(), &limits, &mut |_| {});
        assert!(matches!(result, Err(OsmError::TooLarge(_))));
        let limits = ReadLimits {
            max_nodes_per_way: 1,
            ..ReadLimits::default()
        };
        let text = "<osm><way id='1'><nd ref='1'/><nd ref='2'/></way></osm>";
        let data = read_xml(text.as_bytes(), &limits, &mut |_| {}).unwrap();
        assert!(data.ways.is_empty());
        assert_eq!(data.skipped.len(), 1);
    }
}
