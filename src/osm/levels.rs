//! OSM level strings ("0", "1.5", "-1;0", "0-3", "-1--3") to the integer floors of a
//! floor plan (docs/FORMATS.md section 2, "Imported buildings").
//!
//! A floor plan's level is an integer, while OSM writes landings and mezzanines between
//! floors ("-0.3", "1.5"). Such a level joins the floor below (`floor`): a station's
//! chain of landings from the platforms up to the hall then stays on the platforms' floor
//! until its last flight of steps climbs to the hall's, which is how a robot rides it.

use std::collections::BTreeSet;

/// The most floors one level string may name ("-5-200" names none: refused).
pub const MAX_LEVELS_PER_TAG: usize = 64;

/// The floors a level string names, lowest first; `None` for a string that names none
/// (empty, not numbers, a range wider than [`MAX_LEVELS_PER_TAG`]).
pub fn parse_levels(text: &str) -> Option<BTreeSet<i64>> {
    let mut floors = BTreeSet::new();
    for part in text.split(';') {
        let part = part.trim();
        if part.is_empty() {
            continue;
        }
        let (low, high) = match split_range(part) {
            Some((a, b)) => (parse_one(a)?, parse_one(b)?),
            None => {
                let one = parse_one(part)?;
                (one, one)
            }
        };
        let (low, high) = if low <= high {
            (low, high)
        } else {
            (high, low)
        };
        if high - low > MAX_LEVELS_PER_TAG as i64 {
            return None;
        }
        floors.extend(low..=high);
        if floors.len() > MAX_LEVELS_PER_TAG {
            return None;
        }
    }
    (!floors.is_empty()).then_some(floors)
}

/// One level number to its floor: fractions join the floor below.
fn parse_one(text: &str) -> Option<i64> {
    let value: f64 = text.trim().parse().ok()?;
    if !value.is_finite() || value.abs() > 1000.0 {
        return None;
    }
    Some(value.floor() as i64)
}

/// "0-3" to ("0", "3"); "-1-3" to ("-1", "3"); "-3--1" to ("-3", "-1"); "-1" to none.
fn split_range(part: &str) -> Option<(&str, &str)> {
    // A range's dash follows a digit (or the point of "1.") of its first number.
    let bytes = part.as_bytes();
    (1..bytes.len())
        .find(|&i| bytes[i] == b'-' && (bytes[i - 1].is_ascii_digit() || bytes[i - 1] == b'.'))
        .map(|i| (&part[..i], &part[i + 1..]))
}

/// The floors a feature stands on: its `level` (default floor 0 when it has none, as OSM
/// means an untagged feature to be on the ground) and its `repeat_on`. `None` when a tag
/// it has names no floor (the feature is then dropped and the report says why).
pub fn feature_levels(level: Option<&str>, repeat_on: Option<&str>) -> Option<BTreeSet<i64>> {
    let mut floors = match level {
        Some(text) => parse_levels(text)?,
        None => BTreeSet::from([0]),
    };
    if let Some(text) = repeat_on {
        floors.extend(parse_levels(text)?);
    }
    (floors.len() <= MAX_LEVELS_PER_TAG).then_some(floors)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(text: &str) -> Vec<i64> {
        parse_levels(text)
            .map(|s| s.into_iter().collect())
            .unwrap_or_default()
    }

    #[test]
    fn level_strings_as_osm_writes_them() {
        assert_eq!(levels("0"), [0]);
        assert_eq!(levels("3"), [3]);
        assert_eq!(levels("-1"), [-1]);
        assert_eq!(levels("1.5"), [1]);
        assert_eq!(levels("-0.3"), [-1]);
        assert_eq!(levels("-1;0"), [-1, 0]);
        assert_eq!(levels("-1;-0.5;0"), [-1, 0]);
        assert_eq!(levels("0-3"), [0, 1, 2, 3]);
        assert_eq!(levels("-1-3"), [-1, 0, 1, 2, 3]);
        assert_eq!(levels("-3--1"), [-3, -2, -1]);
        assert_eq!(levels("3-0"), [0, 1, 2, 3]);
        assert_eq!(levels(" 1 ; 2 "), [1, 2]);
        assert_eq!(levels("0;2-3"), [0, 2, 3]);
    }

    #[test]
    fn strings_that_name_no_floor_are_refused() {
        for bad in [
            "", ";", "ground", "EG", "1-", "-", "0-1000", "nan", "inf", "1e9",
        ] {
            assert!(parse_levels(bad).is_none(), "{bad:?}");
        }
    }

    #[test]
    fn repeat_on_adds_floors_and_no_level_means_the_ground() {
        let floors = feature_levels(Some("-1"), Some("1-3")).unwrap();
        assert_eq!(floors.into_iter().collect::<Vec<_>>(), [-1, 1, 2, 3]);
        assert_eq!(
            feature_levels(None, None)
                .unwrap()
                .into_iter()
                .collect::<Vec<_>>(),
            [0]
        );
        assert!(feature_levels(Some("x"), None).is_none());
        assert!(feature_levels(Some("0"), Some("x")).is_none());
    }
}
