//! What a generated building is asked to be: its size, levels and layout, the share of
//! each feature (loops, halls, dead ends, doors, lifts, one-way corridors, signs), the
//! bounds every option is checked against, and a whole mix of them drawn from one seed.

use super::*;

/// How the corridors of a level are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    /// Straight corridors on a grid with uneven spacing.
    Grid,
    /// Junctions jittered and thinned, some diagonal corridors.
    Irregular,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GenerateOptions {
    pub seed: u64,
    /// Corridor junctions over all levels (places, lift lobbies and spurs come on top).
    pub junctions: usize,
    pub levels: usize,
    pub layout: Layout,
    /// Open halls per level.
    pub halls_per_level: usize,
    /// Share of the corridors beyond a spanning tree that are built (0: a tree, 1: the
    /// full grid).
    pub loops: f64,
    /// Share of junctions with a dead-end spur.
    pub dead_ends: f64,
    /// Places per junction.
    pub places_per_junction: f64,
    /// Share of places whose door lies on a corridor's own line.
    pub doors_on_line: f64,
    /// Share of the loop corridors that are one way.
    pub one_way: f64,
    /// Share of junctions (walkable degree >= 3) with boards.
    pub sign_density: f64,
    /// "Toilets" and "Lift Lobby" on every level under the same name.
    pub repeated_names: bool,
    /// Towers and exits whose names differ by one letter or digit.
    pub near_names: bool,
    /// Wards reachable only through their tower.
    pub nested_places: bool,
    /// Departments carry their name over their doors (`signage`'s name boards).
    pub department_boards: bool,
    /// The way into each area is signed with its zone's places (`signage::zones`).
    pub zone_directories: bool,
}

impl Default for GenerateOptions {
    fn default() -> Self {
        GenerateOptions {
            seed: 0,
            junctions: 40,
            levels: 1,
            layout: Layout::Grid,
            halls_per_level: 0,
            loops: 0.3,
            dead_ends: 0.1,
            places_per_junction: 0.4,
            doors_on_line: 0.15,
            one_way: 0.0,
            sign_density: 1.0,
            repeated_names: true,
            near_names: true,
            nested_places: true,
            department_boards: true,
            zone_directories: true,
        }
    }
}

/// Bounds of the options (a building of 5,000 junctions builds in well under a second).
pub const MAX_JUNCTIONS: usize = 5_000;
pub const MAX_LEVELS: usize = 8;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GenerateError {
    #[error("{0}")]
    BadOption(String),
    #[error("the generated plan does not load: {0}")]
    Invalid(String),
}

impl GenerateOptions {
    /// A building drawn from `seed`: size (mostly 10-300 junctions, now and then up to
    /// 2,000), levels, layout and every feature mixed; for held-out benchmarks.
    pub fn mixed(seed: u64) -> GenerateOptions {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6d61_7067_656e);
        let junctions = match rng.random_range(0..20) {
            0 => rng.random_range(300..=2_000),
            1..=6 => rng.random_range(10..=40),
            _ => rng.random_range(40..=300),
        };
        GenerateOptions {
            seed,
            junctions,
            levels: if junctions < 30 {
                1
            } else {
                rng.random_range(1..=4)
            },
            layout: if rng.random_bool(0.5) {
                Layout::Grid
            } else {
                Layout::Irregular
            },
            halls_per_level: rng.random_range(0..=2),
            loops: rng.random_range(0.0..0.6),
            dead_ends: rng.random_range(0.0..0.25),
            places_per_junction: rng.random_range(0.2..0.7),
            doors_on_line: rng.random_range(0.0..0.4),
            one_way: rng.random_range(0.0..0.3),
            sign_density: [0.34, 0.5, 0.75, 1.0][rng.random_range(0..4)],
            repeated_names: rng.random_bool(0.7),
            near_names: rng.random_bool(0.7),
            nested_places: rng.random_bool(0.5),
            department_boards: true,
            zone_directories: true,
        }
    }

    pub(super) fn validate(&self) -> Result<(), GenerateError> {
        let bad = |m: String| Err(GenerateError::BadOption(m));
        if !(4..=MAX_JUNCTIONS).contains(&self.junctions) {
            return bad(format!(
                "junctions must be 4..={MAX_JUNCTIONS}, not {}",
                self.junctions
            ));
        }
        if !(1..=MAX_LEVELS).contains(&self.levels) {
            return bad(format!(
                "levels must be 1..={MAX_LEVELS}, not {}",
                self.levels
            ));
        }
        if self.junctions / self.levels < 4 {
            return bad("at least 4 junctions per level".into());
        }
        if self.halls_per_level > 20 {
            return bad("at most 20 halls per level".into());
        }
        for (name, v, hi) in [
            ("loops", self.loops, 1.0),
            ("dead ends", self.dead_ends, 1.0),
            ("places per junction", self.places_per_junction, 3.0),
            ("doors on line", self.doors_on_line, 1.0),
            ("one way", self.one_way, 1.0),
            ("sign density", self.sign_density, 1.0),
        ] {
            if !(v.is_finite() && (0.0..=hi).contains(&v)) {
                return bad(format!("{name} must be in 0..={hi}, not {v}"));
            }
        }
        Ok(())
    }
}
