//! A room-number range as the recogniser reads it, mended back to what the sign prints.
//!
//! Why: a range ("Rooms 2-203 to 2-276") is two numbers around a two-letter word, and
//! the recogniser's damage to it is of a few kinds, whatever the building: the short
//! joining word misread ("t9", "fo", "le") or glued to a number ("2270to2-276"), a
//! hyphen dropped from one end when the other has it ("2-101 to 2129") or read as a
//! colon, and the noun before it misspelt ("Ro9ms"). The numbers themselves are left as
//! read: a wrong digit cannot be told from a right one here. A text is changed only when
//! the mended one is a valid range (`room_range::RoomRange`: one prefix, ascending).

use crate::room_range::RoomRange;

/// Nouns signs put before a range of numbers.
const RANGE_NOUNS: [&str; 12] = [
    "Rooms",
    "Room",
    "Wards",
    "Ward",
    "Suites",
    "Offices",
    "Labs",
    "Beds",
    "Gates",
    "Platforms",
    "Bays",
    "Units",
];

/// The least normalised Levenshtein similarity of a misread noun to its word.
const NOUN_SIMILARITY: f64 = 0.6;

/// The longest joining word a misread "to" becomes.
const MAX_JOINER_CHARS: usize = 2;

/// The text mended into a room-number range, if it reads as a damaged one.
pub(crate) fn mend(text: &str) -> Option<String> {
    if text.len() > 64 {
        return None;
    }
    let mut tokens: Vec<String> = text
        .split_whitespace()
        .map(|t| t.replace(':', "-"))
        .collect();
    // A joiner glued to a number: "2270to2-276", "2-224 to2-260", "2-101l9".
    tokens = tokens.into_iter().flat_map(|t| unglue(&t)).collect();
    let (noun, rest) = match tokens.len() {
        3 => (None, &tokens[..]),
        4 if tokens[0].chars().all(char::is_alphanumeric)
            && tokens[0].chars().any(char::is_alphabetic) =>
        {
            (Some(mend_noun(&tokens[0])), &tokens[1..])
        }
        _ => return None,
    };
    let joiner = &rest[1];
    if joiner.chars().count() > MAX_JOINER_CHARS
        || !is_number_like(&rest[0])
        || !is_number_like(&rest[2])
    {
        return None;
    }
    let (from, to) = match_separators(&rest[0], &rest[2]);
    let mended = match noun {
        Some(n) => format!("{n} {from} to {to}"),
        None => format!("{from} to {to}"),
    };
    RoomRange::parse(&mended).map(|_| mended)
}

/// A room number's shape: digits, at most one separator, a letter prefix at most.
fn is_number_like(token: &str) -> bool {
    let digits = token.chars().filter(char::is_ascii_digit).count();
    digits >= 2
        && token
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '.')
}

/// A token split where words are glued to a number: a noun before it ("Rooms2-203"),
/// a joiner of at most [`MAX_JOINER_CHARS`] letters between digits ("2270to2-276") or
/// before a number ("to2-260").
fn unglue(token: &str) -> Vec<String> {
    let chars: Vec<char> = token.chars().collect();
    // A noun glued to the first number: "Rooms2-203".
    let lead = chars.iter().take_while(|c| c.is_ascii_alphabetic()).count();
    if lead >= 3 && lead < chars.len() && chars[lead].is_ascii_digit() {
        return vec![
            chars[..lead].iter().collect(),
            chars[lead..].iter().collect(),
        ];
    }
    // The first run of letters (with the digit-like "0", "9", "6" of a misread "to"
    // not counted) that sits between digits.
    for start in 1..chars.len() {
        if !chars[start].is_ascii_alphabetic() || !chars[start - 1].is_ascii_digit() {
            continue;
        }
        let mut end = start;
        while end < chars.len()
            && end - start < MAX_JOINER_CHARS
            && chars[end].is_ascii_alphanumeric()
        {
            end += 1;
        }
        if end < chars.len() && chars[end..].iter().filter(|c| c.is_ascii_digit()).count() >= 2 {
            let left: String = chars[..start].iter().collect();
            let joiner: String = chars[start..end].iter().collect();
            let right: String = chars[end..].iter().collect();
            return vec![left, joiner, right];
        }
    }
    // A joiner glued before a number: "to2-260".
    if chars.len() > 3
        && chars[0].is_ascii_alphabetic()
        && chars[2].is_ascii_digit()
        && chars[1].is_ascii_alphanumeric()
    {
        let rest: String = chars[2..].iter().collect();
        if rest.chars().filter(char::is_ascii_digit).count() >= 2
            && rest.chars().all(|c| c.is_ascii_digit() || c == '-')
        {
            return vec![chars[..2].iter().collect(), rest];
        }
    }
    vec![token.to_string()]
}

/// Both ends written alike: an end with no separator takes the other's ("2129" beside
/// "2-101" is "2-129"), where its digits are as many as the other's prefix and number.
fn match_separators(a: &str, b: &str) -> (String, String) {
    let sep = |t: &str| t.find(['-', '.']);
    let fix = |bare: &str, model: &str| -> String {
        match sep(model) {
            Some(i) if sep(bare).is_none() && bare.len() + 1 == model.len() && i < bare.len() => {
                format!("{}{}{}", &bare[..i], &model[i..i + 1], &bare[i..])
            }
            _ => bare.to_string(),
        }
    };
    (fix(a, b), fix(b, a))
}

/// A misread noun as the range noun it is closest to, if close enough; else as read.
/// Digits in a noun are letters blur made look like them ("R88me", "H66mns": a blurred
/// "o" is a 0, 6, 8 or 9 to the recogniser), so the noun is compared with them read back
/// as those letters too.
fn mend_noun(noun: &str) -> String {
    let read = noun.to_lowercase();
    let as_letters: String = read
        .chars()
        .map(|c| match c {
            '0' | '6' | '8' | '9' => 'o',
            '1' => 'l',
            '5' => 's',
            c => c,
        })
        .collect();
    RANGE_NOUNS
        .iter()
        .map(|n| {
            let n_lower = n.to_lowercase();
            let similarity = strsim::normalized_levenshtein(&read, &n_lower)
                .max(strsim::normalized_levenshtein(&as_letters, &n_lower));
            (n, similarity)
        })
        .filter(|(_, s)| *s >= NOUN_SIMILARITY)
        // On a tie the plural: a range names several.
        .max_by(|a, b| a.1.total_cmp(&b.1).then(a.0.len().cmp(&b.0.len())))
        .map_or_else(|| noun.to_string(), |(n, _)| n.to_string())
}

#[cfg(test)]
mod tests {
    use super::mend;

    #[test]
    fn damaged_ranges_are_mended() {
        for (read, want) in [
            ("Ro9ms 2-203 to 2-276", "Rooms 2-203 to 2-276"),
            ("Rooms 2-203 fo 2-276", "Rooms 2-203 to 2-276"),
            ("2270to2-276", "2-270 to 2-276"),
            ("2-224 to2-260", "2-224 to 2-260"),
            ("Rooms 2-101 t9 2129", "Rooms 2-101 to 2-129"),
            ("Wards 20 t0 64", "Wards 20 to 64"),
            ("6-146 to 6-199", "6-146 to 6-199"),
            ("Rooms2-203 to 2-276", "Rooms 2-203 to 2-276"),
            ("R88me 2-203 18 2-276", "Rooms 2-203 to 2-276"),
            ("H66mns 2-161 6 2-429", "Rooms 2-161 to 2-429"),
        ] {
            assert_eq!(mend(read).as_deref(), Some(want), "{read}");
        }
    }

    #[test]
    fn other_lines_are_left_alone() {
        for read in [
            "Main Elevators",
            "Classroom 2-260",
            "Tower B",
            "Level 1 to 2",
            "2-276 to 2-203",
            "Rooms 2-203 and 2-276",
            "Open 9 to 5",
        ] {
            assert_eq!(mend(read), None, "{read}");
        }
    }
}
