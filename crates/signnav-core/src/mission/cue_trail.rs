//! The ways the robot has walked since a board last told it where its target lies: what
//! a visitor remembers between two boards. Signs stand at some decision points, not all;
//! at an unsigned junction the robot keeps on straight, and when a later board sends it
//! back, the turn it missed lies at a junction it passed. The trail says which ways it
//! has tried towards this target, so the next pass takes another one instead of the same
//! straight way again (the shuttle between two boards that the livelock class
//! was made of).

use std::collections::BTreeSet;

/// What a cue points the robot to: the goal itself, or a place on the way (a landing).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(super) enum TrailTarget {
    Goal,
    Place(String),
}

/// Ways (the robot's own junction and way ids) walked while following one target.
#[derive(Clone, Debug, Default)]
pub(super) struct CueTrail {
    target: Option<TrailTarget>,
    tried: BTreeSet<(usize, usize)>,
}

/// Ways remembered on one trail at most: a mission walks far fewer (the bound keeps a
/// run that never ends from growing it without limit).
const MAX_TRIED_WAYS: usize = 100_000;

impl CueTrail {
    /// A board named `target`: a new target starts an empty trail, the same one keeps
    /// what was tried (the same place signed again, further on).
    pub(super) fn follow(&mut self, target: TrailTarget) {
        if self.target.as_ref() != Some(&target) {
            self.tried.clear();
            self.target = Some(target);
        }
    }

    /// The target being followed, if any board named one.
    pub(super) fn target(&self) -> Option<&TrailTarget> {
        self.target.as_ref()
    }

    /// The robot set off along `way` of `junction`.
    pub(super) fn walked(&mut self, junction: usize, way: usize) {
        if self.target.is_some() && self.tried.len() < MAX_TRIED_WAYS {
            self.tried.insert((junction, way));
        }
    }

    /// Whether `way` of `junction` was walked since the target was last set.
    pub(super) fn tried(&self, junction: usize, way: usize) -> bool {
        self.tried.contains(&(junction, way))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_new_target_forgets_the_old_trail_and_the_same_one_keeps_it() {
        let mut trail = CueTrail::default();
        trail.walked(1, 0);
        assert!(
            !trail.tried(1, 0),
            "nothing is tried before a board names a target"
        );
        trail.follow(TrailTarget::Place("Lifts".into()));
        trail.walked(1, 0);
        assert!(trail.tried(1, 0));
        trail.follow(TrailTarget::Place("Lifts".into()));
        assert!(
            trail.tried(1, 0),
            "the same place signed again keeps the trail"
        );
        trail.follow(TrailTarget::Goal);
        assert!(!trail.tried(1, 0), "the goal signed starts a new trail");
        assert_eq!(trail.target(), Some(&TrailTarget::Goal));
    }
}
