//! Voting over several sampled answers for one sign, as the paper does: a place is kept
//! when at least half of the answers name it, with the direction most answers give it and
//! that direction's vote share as its confidence.

use super::answer::ParsedAnswer;
use crate::cue::{normalize_place_name, Cue, Direction, Directions, Label};
use serde::{Deserialize, Serialize};

/// A cue that won the vote.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VotedCue {
    #[serde(flatten)]
    pub cue: Cue,
    /// Share of the answers that gave this place this direction (0..=1).
    pub confidence: f64,
    /// How many answers named this place at all.
    pub mentions: usize,
}

/// Votes over the answers that could be read. Ties go to what came first (answer order,
/// then cue order), so the result does not depend on which request finished first.
pub fn vote(answers: &[ParsedAnswer]) -> Vec<VotedCue> {
    struct Tally {
        label: Label,
        key: String,
        spellings: Vec<(String, usize)>,
        directions: Vec<(Vec<Direction>, usize)>,
        mentions: usize,
    }
    let voters = answers.len();
    if voters == 0 {
        return Vec::new();
    }
    let mut tallies: Vec<Tally> = Vec::new();
    for answer in answers {
        let mut counted_in_this_answer: Vec<(Label, String)> = Vec::new();
        for cue in &answer.cues {
            let key = normalize_place_name(&cue.place);
            let key = if key.is_empty() {
                cue.place.clone()
            } else {
                key
            };
            if counted_in_this_answer.contains(&(cue.label, key.clone())) {
                continue;
            }
            counted_in_this_answer.push((cue.label, key.clone()));
            let mut dirs = cue.dir.0.clone();
            dirs.sort();
            let position = match tallies
                .iter()
                .position(|t| t.label == cue.label && t.key == key)
            {
                Some(p) => p,
                None => {
                    tallies.push(Tally {
                        label: cue.label,
                        key: key.clone(),
                        spellings: Vec::new(),
                        directions: Vec::new(),
                        mentions: 0,
                    });
                    tallies.len() - 1
                }
            };
            let tally = &mut tallies[position];
            tally.mentions += 1;
            bump(&mut tally.spellings, cue.place.clone());
            bump(&mut tally.directions, dirs);
        }
    }
    tallies
        .into_iter()
        .filter(|t| t.mentions * 2 >= voters)
        .filter_map(|t| {
            let place = first_max(&t.spellings)?.0.clone();
            let (dirs, votes) = first_max(&t.directions)?;
            Some(VotedCue {
                cue: Cue {
                    place,
                    label: t.label,
                    dir: Directions(dirs.clone()),
                },
                confidence: *votes as f64 / voters as f64,
                mentions: t.mentions,
            })
        })
        .collect()
}

fn bump<T: PartialEq>(counts: &mut Vec<(T, usize)>, item: T) {
    match counts.iter_mut().find(|(x, _)| *x == item) {
        Some((_, n)) => *n += 1,
        None => counts.push((item, 1)),
    }
}

/// The entry with the largest count; the earliest among equals.
fn first_max<T>(counts: &[(T, usize)]) -> Option<&(T, usize)> {
    counts
        .iter()
        .fold(None, |best: Option<&(T, usize)>, c| match best {
            Some(b) if b.1 >= c.1 => Some(b),
            _ => Some(c),
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::perception::vlm::answer::parse_answer;

    #[test]
    fn majority_direction_wins_with_its_share_as_confidence() {
        let answers: Vec<_> = [
            "{'T': {'TOWER B': 'RIGHT', 'EXIT': 'LEFT'}}",
            "{'T': {'Tower B': 'RIGHT'}}",
            "{'T': {'TOWER B': 'STRAIGHT', 'EXIT': 'LEFT'}}",
            "{'T': {'TOWER B': 'RIGHT', 'CAFE': 'BACK'}}",
            "{'T': {'TOWER B': 'RIGHT', 'EXIT': 'LEFT'}}",
        ]
        .iter()
        .map(|a| parse_answer(a))
        .collect();
        let voted = vote(&answers);
        assert_eq!(voted.len(), 2, "{voted:?}");
        assert_eq!(voted[0].cue.place, "TOWER B");
        assert_eq!(voted[0].cue.dir, Directions::one(Direction::Right));
        assert!((voted[0].confidence - 0.8).abs() < 1e-12);
        assert_eq!(voted[0].mentions, 5);
        assert_eq!(voted[1].cue.place, "EXIT");
        assert!((voted[1].confidence - 0.6).abs() < 1e-12);
    }

    #[test]
    fn list_directions_vote_as_sets_and_ties_go_to_the_first_answer() {
        let answers: Vec<_> = [
            "{'T': {'A': ['LEFT', 'STRAIGHT']}}",
            "{'T': {'A': ['STRAIGHT', 'LEFT']}}",
            "{'T': {'A': 'BACK'}}",
            "{'T': {'A': 'BACK'}}",
        ]
        .iter()
        .map(|a| parse_answer(a))
        .collect();
        let voted = vote(&answers);
        assert_eq!(
            voted[0].cue.dir.0,
            vec![Direction::Straight, Direction::Left]
        );
        assert!((voted[0].confidence - 0.5).abs() < 1e-12);
    }
}
