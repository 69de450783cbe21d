//! Room numbers and the ranges of them that signs print ("Rooms 2-203 to 2-276",
//! "2-224 to 2-260", "Wards 20 to 64"): a cue that names a range points the way to every
//! room whose number lies in it, so a robot sent to room 2-241 follows "2-224 to 2-260".
//!
//! A room number is a run of digits, optionally after a prefix of digits or letters and a
//! hyphen or dot ("2-241", "B.104", "6-146", "2086"); two numbers are comparable only
//! when their prefixes are equal (a range "2-203 to 2-276" says nothing of room 3-210).

use serde::{Deserialize, Serialize};

/// A room number as printed: its prefix (floor or wing, upper-cased, may be empty) and
/// its number within that prefix.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct RoomNumber {
    pub prefix: String,
    pub number: u32,
    /// Digits of `number` as printed (leading zeros kept: "B-012" has 3).
    pub digits: u8,
}

/// The longest room-number token read (longer is no room number: a phone number).
const MAX_TOKEN_CHARS: usize = 12;

impl RoomNumber {
    /// A room number token ("2-241", "B.104", "2086"); `None` for anything else.
    pub fn parse_token(token: &str) -> Option<RoomNumber> {
        let token = token.trim();
        if token.is_empty() || token.len() > MAX_TOKEN_CHARS {
            return None;
        }
        let (prefix, digits) = match token.rfind(['-', '.']) {
            Some(i) => (&token[..i], &token[i + 1..]),
            None => ("", token),
        };
        if digits.is_empty()
            || digits.len() > 6
            || !digits.chars().all(|c| c.is_ascii_digit())
            || !prefix.chars().all(|c| c.is_ascii_alphanumeric())
        {
            return None;
        }
        // A bare number of one digit is a floor or an exit, not a room.
        if prefix.is_empty() && digits.len() < 2 {
            return None;
        }
        Some(RoomNumber {
            prefix: prefix.to_ascii_uppercase(),
            number: digits.parse().ok()?,
            digits: digits.len() as u8,
        })
    }

    /// The room number a name or goal ends in ("Room 2-241", "room 2-241", "2-241",
    /// "Classroom 2-260"): its last token, if that is a room number.
    pub fn in_name(name: &str) -> Option<RoomNumber> {
        name.split_whitespace().last().and_then(Self::parse_token)
    }
}

/// A range of room numbers a sign names, with the word before it if any ("Rooms").
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RoomRange {
    pub noun: Option<String>,
    pub from: RoomNumber,
    pub to: RoomNumber,
}

/// Words that join a range's two ends.
const JOINERS: [&str; 4] = ["to", "-", "–", "—"];

impl RoomRange {
    /// The range a cue's text names: `[noun] A to B` (or `A - B`) with A and B room
    /// numbers of one prefix, A no larger than B. `None` for any other text.
    pub fn parse(text: &str) -> Option<RoomRange> {
        let tokens: Vec<&str> = text.split_whitespace().collect();
        if !(3..=4).contains(&tokens.len()) {
            return None;
        }
        let (noun, rest) = if tokens.len() == 4 {
            let word = tokens[0];
            if !word.chars().all(char::is_alphabetic) {
                return None;
            }
            (Some(word.to_string()), &tokens[1..])
        } else {
            (None, &tokens[..])
        };
        if !JOINERS.iter().any(|j| rest[1].eq_ignore_ascii_case(j)) {
            return None;
        }
        let from = RoomNumber::parse_token(rest[0])?;
        let to = RoomNumber::parse_token(rest[2])?;
        (from.prefix == to.prefix && from.number <= to.number).then_some(RoomRange {
            noun,
            from,
            to,
        })
    }

    /// Whether `room` lies in the range (its ends included).
    pub fn holds(&self, room: &RoomNumber) -> bool {
        room.prefix == self.from.prefix
            && (self.from.number..=self.to.number).contains(&room.number)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_as_signs_print_them_parse_and_hold_their_rooms() {
        let r = RoomRange::parse("Rooms 2-203 to 2-276").unwrap();
        assert_eq!(r.noun.as_deref(), Some("Rooms"));
        assert!(r.holds(&RoomNumber::in_name("room 2-241").unwrap()));
        assert!(r.holds(&RoomNumber::in_name("2-276").unwrap()));
        assert!(!r.holds(&RoomNumber::in_name("2-277").unwrap()));
        assert!(!r.holds(&RoomNumber::in_name("3-241").unwrap()));
        let c = RoomRange::parse("2-224 to 2-260").unwrap();
        assert!(c.holds(&RoomNumber::in_name("2-241").unwrap()));
        assert!(!c.holds(&RoomNumber::in_name("2-261").unwrap()));
        assert!(!c.holds(&RoomNumber::in_name("2-223").unwrap()));
        let bare = RoomRange::parse("6-146 to 6-199").unwrap();
        assert_eq!(bare.noun, None);
        assert!(bare.holds(&RoomNumber::in_name("Room 6-150").unwrap()));
        let wards = RoomRange::parse("Wards 20 to 64").unwrap();
        assert!(wards.holds(&RoomNumber::in_name("Ward 31").unwrap()));
        assert!(!wards.holds(&RoomNumber::in_name("Ward 65").unwrap()));
        assert!(RoomRange::parse("B.101 - B.140").is_some());
    }

    #[test]
    fn names_that_are_no_range_do_not_parse() {
        for text in [
            "Tower B",
            "Main Elevators",
            "Classroom 2-260",
            "2-276 to 2-203",
            "2-203 to 3-276",
            "Rooms 2-203 and 2-276",
            "Level 1 to 2",
            "",
        ] {
            assert_eq!(RoomRange::parse(text), None, "{text}");
        }
        assert_eq!(RoomNumber::in_name("Tower B"), None);
        assert_eq!(RoomNumber::in_name("Exit 2"), None);
    }
}
