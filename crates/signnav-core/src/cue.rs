//! Directions, cues and sign readings (docs/FORMATS.md section 1), and fuzzy matching of
//! place names as signs and parsers write them.

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// An arrow direction in the sign's own frame: you stand in front of the sign, facing it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Direction {
    Straight,
    StraightLeft,
    Left,
    BackLeft,
    Back,
    BackRight,
    Right,
    StraightRight,
    /// "You are here": the place is at the sign.
    Locational,
    /// Arrows pointing at the floor, as on overhead boards.
    Down,
    DownLeft,
    DownRight,
    Up,
}

/// Every direction, in the order of docs/FORMATS.md.
pub const ALL_DIRECTIONS: [Direction; 13] = [
    Direction::Straight,
    Direction::StraightLeft,
    Direction::Left,
    Direction::BackLeft,
    Direction::Back,
    Direction::BackRight,
    Direction::Right,
    Direction::StraightRight,
    Direction::Locational,
    Direction::Down,
    Direction::DownLeft,
    Direction::DownRight,
    Direction::Up,
];

/// The eight planar sectors, counter-clockwise from straight.
pub const PLANAR_DIRECTIONS: [Direction; 8] = [
    Direction::Straight,
    Direction::StraightLeft,
    Direction::Left,
    Direction::BackLeft,
    Direction::Back,
    Direction::BackRight,
    Direction::Right,
    Direction::StraightRight,
];

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("unknown direction label {label:?} (expected one of straight, straight-left, left, back-left, back, back-right, right, straight-right, locational, down, down-left, down-right, up)")]
pub struct UnknownDirection {
    pub label: String,
}

impl Direction {
    /// The canonical label of docs/FORMATS.md.
    pub fn label(self) -> &'static str {
        match self {
            Direction::Straight => "straight",
            Direction::StraightLeft => "straight-left",
            Direction::Left => "left",
            Direction::BackLeft => "back-left",
            Direction::Back => "back",
            Direction::BackRight => "back-right",
            Direction::Right => "right",
            Direction::StraightRight => "straight-right",
            Direction::Locational => "locational",
            Direction::Down => "down",
            Direction::DownLeft => "down-left",
            Direction::DownRight => "down-right",
            Direction::Up => "up",
        }
    }

    /// Parses a label case-insensitively, ignoring spaces, `_` and `-`
    /// (`STRAIGHT-RIGHT`, `straight right` and `straight_right` are the same).
    pub fn parse(label: &str) -> Result<Direction, UnknownDirection> {
        let squashed: String = label
            .chars()
            .filter(|c| !matches!(c, ' ' | '_' | '-' | '\t'))
            .flat_map(char::to_lowercase)
            .collect();
        ALL_DIRECTIONS
            .iter()
            .copied()
            .find(|d| d.label().replace('-', "") == squashed)
            .ok_or_else(|| UnknownDirection {
                label: label.to_string(),
            })
    }

    /// Bearing relative to the viewer's heading in degrees, counter-clockwise positive, as
    /// navigation interprets it. `None` for `locational`.
    ///
    /// Floor-pointing arrows on overhead boards mean "this way, ahead" in practice, so
    /// `down` and `up` navigate as `straight`, and `down-left`/`down-right` as
    /// `straight-left`/`straight-right`. They are still kept as read everywhere else.
    pub fn navigation_offset_deg(self) -> Option<f64> {
        Some(match self {
            Direction::Straight | Direction::Down | Direction::Up => 0.0,
            Direction::StraightLeft | Direction::DownLeft => 45.0,
            Direction::Left => 90.0,
            Direction::BackLeft => 135.0,
            Direction::Back => 180.0,
            Direction::BackRight => -135.0,
            Direction::Right => -90.0,
            Direction::StraightRight | Direction::DownRight => -45.0,
            Direction::Locational => return None,
        })
    }

    /// The planar sector nearest a relative bearing (degrees, counter-clockwise).
    pub fn from_offset_deg(offset_deg: f64) -> Direction {
        let wrapped = crate::geometry::wrap_deg(offset_deg);
        let sector = ((wrapped + 360.0 + 22.5) / 45.0).floor() as usize % 8;
        PLANAR_DIRECTIONS[sector]
    }
}

impl fmt::Display for Direction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

impl Serialize for Direction {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.label())
    }
}

impl<'de> Deserialize<'de> for Direction {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let label = String::deserialize(d)?;
        Direction::parse(&label).map_err(serde::de::Error::custom)
    }
}

/// Whether a place was written as text or drawn as a symbol.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Label {
    Text,
    Symbol,
}

/// One direction or several (a place shown with several arrows). Serialized as a string
/// when there is one, as a list otherwise, so files written by hand stay simple.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Directions(pub Vec<Direction>);

impl Directions {
    pub fn one(direction: Direction) -> Self {
        Directions(vec![direction])
    }
    pub fn iter(&self) -> impl Iterator<Item = Direction> + '_ {
        self.0.iter().copied()
    }
    pub fn is_locational(&self) -> bool {
        self.0.contains(&Direction::Locational)
    }

    /// Which way up an arrow points on a board at a lift or stairs: +1 for `up`, -1 for
    /// `down`, 0 for none. Elsewhere the same arrows mean straight on (overhead boards'
    /// floor-pointing convention), so a reader keeps both meanings and the junction
    /// decides: an up arrow where a way leads up is that way (docs/FORMATS.md section 1).
    pub fn vertical_sense(&self) -> i64 {
        if self.0.contains(&Direction::Up) {
            1
        } else if self.0.contains(&Direction::Down) {
            -1
        } else {
            0
        }
    }

    /// World bearings (degrees) these arrows point to on a board whose face points along
    /// `facing_deg`: you read it looking along `facing + 180`, so each arrow points to
    /// `facing + 180 + offset` (docs/FORMATS.md section 1). Locational gives none.
    pub fn world_bearings_deg(&self, facing_deg: f64) -> Vec<f64> {
        self.iter()
            .filter_map(|d| d.navigation_offset_deg())
            .map(|off| crate::geometry::wrap_deg(facing_deg + 180.0 + off))
            .collect()
    }
}

impl Serialize for Directions {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.0.len() == 1 {
            self.0[0].serialize(s)
        } else {
            self.0.serialize(s)
        }
    }
}

impl<'de> Deserialize<'de> for Directions {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum OneOrMany {
            One(String),
            Many(Vec<String>),
        }
        let labels = match OneOrMany::deserialize(d)? {
            OneOrMany::One(label) => vec![label],
            OneOrMany::Many(labels) => labels,
        };
        if labels.is_empty() {
            return Err(serde::de::Error::custom(
                "a cue needs at least one direction",
            ));
        }
        labels
            .iter()
            .map(|l| Direction::parse(l))
            .collect::<Result<Vec<_>, _>>()
            .map(Directions)
            .map_err(serde::de::Error::custom)
    }
}

/// A cue printed on a sign: a place, how it was shown, and where it is.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Cue {
    pub place: String,
    pub label: Label,
    pub dir: Directions,
}

impl Cue {
    pub fn text(place: &str, direction: Direction) -> Cue {
        Cue {
            place: place.to_string(),
            label: Label::Text,
            dir: Directions::one(direction),
        }
    }
}

/// Uppercase, alphanumerics only: the key names are compared on.
pub fn normalize_place_name(name: &str) -> String {
    name.chars()
        .filter(|c| c.is_alphanumeric())
        .flat_map(char::to_uppercase)
        .collect()
}

fn name_tokens(name: &str) -> Vec<String> {
    name.split(|c: char| !c.is_alphanumeric())
        .filter(|t| !t.is_empty())
        .map(|t| t.to_uppercase())
        .collect()
}

/// Similarity in [0, 1] of a name as read on a sign and a known place name.
///
/// Tolerates case, spacing and punctuation, OCR-like edits ("TUDY" for "STUDY") and
/// truncation or decoration ("TOWER B(WARDS)" for "Tower B"), but never confuses names
/// that differ only in an identifier token, short or numbered ("Tower A" vs "Tower B",
/// "Exit 2" vs "Exit 3", "Room 099" vs "Room 009"): those are different places with
/// near-identical spelling.
pub fn place_name_similarity(read: &str, known: &str) -> f64 {
    let a = normalize_place_name(read);
    let b = normalize_place_name(known);
    if a.is_empty() || b.is_empty() {
        return 0.0;
    }
    if a == b {
        return 1.0;
    }
    let tokens_a = name_tokens(read);
    let tokens_b = name_tokens(known);
    if tokens_a.len() == tokens_b.len() {
        // A short token or a number is an identifier: "Room 099" is no misspelt
        // "Room 009", whatever the edit distance says.
        let is_identifier = |t: &String| t.len() <= 2 || t.chars().any(|c| c.is_ascii_digit());
        let identifier_differs = tokens_a
            .iter()
            .zip(&tokens_b)
            .any(|(x, y)| x != y && (is_identifier(x) || is_identifier(y)));
        if identifier_differs {
            return 0.0;
        }
    }
    // A partial reading of a longer name whose missing words hold an identifier ("TOWER"
    // for "Tower A", "VISITOR" for "Visitor Lift Lobby A") could be any of its siblings:
    // no match, however alike the spelling.
    if tokens_a.len() < tokens_b.len() && b.starts_with(a.as_str()) {
        let missing = &tokens_b[tokens_a.len()..];
        let identifier = |t: &String| t.len() <= 2 || t.chars().any(|c| c.is_ascii_digit());
        if missing.iter().any(identifier) {
            return 0.0;
        }
    }
    let (short, long) = if a.len() <= b.len() {
        (&a, &b)
    } else {
        (&b, &a)
    };
    if short.chars().count() >= 4 && long.starts_with(short.as_str()) {
        // A truncated name or one with a decoration appended: strong, and stronger the
        // more of the long name it covers.
        let ratio = short.chars().count() as f64 / long.chars().count() as f64;
        return 0.85 + 0.1 * ratio;
    }
    strsim::normalized_damerau_levenshtein(&a, &b)
}

/// Names at or above this similarity are taken to be the same place.
pub const PLACE_MATCH_THRESHOLD: f64 = 0.75;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_partial_name_missing_an_identifier_matches_none_of_its_siblings() {
        assert_eq!(place_name_similarity("TOWER", "Tower A"), 0.0);
        assert_eq!(
            place_name_similarity("VISITOR", "Visitor Lift Lobby A"),
            0.0
        );
        assert_eq!(place_name_similarity("EXIT", "Exit 11"), 0.0);
        // Decorated or whole names still match, and a partial name with no identifier
        // missing still does.
        assert!(place_name_similarity("TOWER A(CLINICS)", "Tower A") >= 0.85);
        assert!(place_name_similarity("VISITOR LIFT LOBBY A", "Visitor Lift Lobby A") >= 0.99);
        assert!(place_name_similarity("EMERGENCY", "Emergency Department") >= 0.75);
    }

    #[test]
    fn direction_labels_parse_loosely() {
        for s in [
            "STRAIGHT-RIGHT",
            "straight right",
            "straight_right",
            "Straight-Right",
        ] {
            assert_eq!(Direction::parse(s), Ok(Direction::StraightRight));
        }
        assert!(Direction::parse("sideways").is_err());
        for d in ALL_DIRECTIONS {
            assert_eq!(Direction::parse(d.label()), Ok(d));
        }
    }

    #[test]
    fn sectors_round_trip() {
        for d in PLANAR_DIRECTIONS {
            let off = d.navigation_offset_deg().unwrap_or(0.0);
            assert_eq!(Direction::from_offset_deg(off), d);
            assert_eq!(Direction::from_offset_deg(off + 20.0), d);
            assert_eq!(Direction::from_offset_deg(off - 20.0), d);
        }
        assert_eq!(Direction::from_offset_deg(-180.0), Direction::Back);
    }

    #[test]
    fn directions_serialize_as_string_or_list() {
        let one: Directions = serde_json::from_str("\"LEFT\"").unwrap();
        assert_eq!(serde_json::to_string(&one).unwrap(), "\"left\"");
        let many: Directions = serde_json::from_str("[\"left\", \"straight right\"]").unwrap();
        assert_eq!(
            serde_json::to_string(&many).unwrap(),
            "[\"left\",\"straight-right\"]"
        );
        assert!(serde_json::from_str::<Directions>("[]").is_err());
        assert!(serde_json::from_str::<Directions>("\"upwards\"").is_err());
    }

    #[test]
    fn names_match_fuzzily_but_not_across_identifiers() {
        assert_eq!(place_name_similarity("TOWER B", "Tower B"), 1.0);
        assert_eq!(place_name_similarity("towerb", "Tower B"), 1.0);
        assert!(place_name_similarity("TUDY", "STUDY") >= PLACE_MATCH_THRESHOLD);
        assert!(place_name_similarity("TOWER B(WARDS)", "Tower B") >= PLACE_MATCH_THRESHOLD);
        assert!(place_name_similarity("RADIOLOG", "Radiology") >= PLACE_MATCH_THRESHOLD);
        assert!(place_name_similarity("PHARMACV", "Pharmacy") >= PLACE_MATCH_THRESHOLD);
        assert_eq!(place_name_similarity("TOWER A", "Tower B"), 0.0);
        assert_eq!(place_name_similarity("EXIT 2", "Exit 3"), 0.0);
        assert_eq!(place_name_similarity("Room 099", "Room 009"), 0.0);
        assert_eq!(place_name_similarity("Room 2-241", "Room 2-247"), 0.0);
        assert!(place_name_similarity("CAFE", "Pharmacy") < PLACE_MATCH_THRESHOLD);
        assert_eq!(place_name_similarity("", "Pharmacy"), 0.0);
    }
}
