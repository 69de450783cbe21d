//! Varied sign boards: the layouts, colour schemes, typefaces and arrow forms real
//! wayfinding signs use, chosen per sign from a seed, so that readers are tested on more
//! than one look. The classic look ([`BoardStyle::classic`]) is the board of
//! [`super::render_board`].
//!
//! What varies (docs/FORMATS.md "Sign boards as pictures" lists it for users):
//! - layout: an arrow before each line, an arrow after each line, one arrow heading each
//!   group of lines, columns headed by an arrow, panels split by dividers with one big
//!   arrow per panel;
//! - colours: white on blue, green, black, maroon or grey, black on yellow, dark on white;
//! - typeface: DejaVu Sans Bold (also condensed), Sans, Serif Bold, Sans Mono Bold;
//! - arrows: solid (thick or thin shaft, wide or narrow head), open chevron, in a disc, in
//!   a rounded square, the font's own arrow characters, and U-turns for "back";
//! - a second, smaller line under each name in another language (Malay), which names the
//!   same place and is no extra cue;
//! - places the sign stands at ("You are here" cues) as a header panel in inverted colours.
//!
//! The board drawn in a style is `super::painter`'s; the arrow glyphs `super::arrow_glyphs`'.

use super::font;
use crate::floorplan::SignFeature;
use ab_glyph::FontRef;
use image::Rgb;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;

/// How lines and arrows are arranged on the board.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoardLayout {
    /// Each line starts with its arrow(s): `<- TOWER B`.
    ArrowBeforeText,
    /// Each line ends with its arrow(s): `TOWER B ->`.
    ArrowAfterText,
    /// Lines with the same direction are grouped under one arrow on its own row.
    ArrowHeadsGroup,
    /// Groups side by side, each column headed by its arrow (two or three groups).
    ArrowColumns,
    /// Groups in panels split by divider lines; one big arrow left of each panel's lines.
    SplitPanels,
}

pub const LAYOUTS: [BoardLayout; 5] = [
    BoardLayout::ArrowBeforeText,
    BoardLayout::ArrowAfterText,
    BoardLayout::ArrowHeadsGroup,
    BoardLayout::ArrowColumns,
    BoardLayout::SplitPanels,
];

/// A panel colour and the ink printed on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ColourScheme {
    pub name: &'static str,
    pub panel: Rgb<u8>,
    pub ink: Rgb<u8>,
}

pub const SCHEMES: [ColourScheme; 7] = [
    ColourScheme {
        name: "white on blue",
        panel: super::PANEL_RGB,
        ink: super::INK_RGB,
    },
    ColourScheme {
        name: "white on green",
        panel: Rgb([0, 112, 60]),
        ink: Rgb([248, 248, 248]),
    },
    ColourScheme {
        name: "black on yellow",
        panel: Rgb([250, 204, 20]),
        ink: Rgb([22, 22, 22]),
    },
    ColourScheme {
        name: "white on black",
        panel: Rgb([26, 26, 30]),
        ink: Rgb([238, 238, 238]),
    },
    ColourScheme {
        name: "dark on white",
        panel: Rgb([244, 244, 238]),
        ink: Rgb([28, 40, 64]),
    },
    ColourScheme {
        name: "white on maroon",
        panel: Rgb([112, 24, 40]),
        ink: Rgb([250, 250, 250]),
    },
    ColourScheme {
        name: "white on grey",
        panel: Rgb([84, 90, 98]),
        ink: Rgb([250, 250, 250]),
    },
];

/// The typeface of the board's text.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BoardFont {
    SansBold,
    /// Sans Bold drawn 80% as wide.
    SansBoldCondensed,
    Sans,
    SerifBold,
    MonoBold,
}

pub const FONTS: [BoardFont; 5] = [
    BoardFont::SansBold,
    BoardFont::SansBoldCondensed,
    BoardFont::Sans,
    BoardFont::SerifBold,
    BoardFont::MonoBold,
];

impl BoardFont {
    pub(super) fn face(self) -> &'static FontRef<'static> {
        fn parse(
            cell: &'static OnceLock<FontRef<'static>>,
            ttf: &'static [u8],
        ) -> &'static FontRef<'static> {
            cell.get_or_init(|| match FontRef::try_from_slice(ttf) {
                Ok(f) => f,
                // Compiled-in bytes, checked by a unit test: a build defect, not input.
                Err(e) => unreachable!("a bundled font does not parse: {e}"),
            })
        }
        static SANS: OnceLock<FontRef<'static>> = OnceLock::new();
        static SERIF: OnceLock<FontRef<'static>> = OnceLock::new();
        static MONO: OnceLock<FontRef<'static>> = OnceLock::new();
        match self {
            BoardFont::SansBold | BoardFont::SansBoldCondensed => font(),
            BoardFont::Sans => parse(&SANS, crate::font::SANS_TTF),
            BoardFont::SerifBold => parse(&SERIF, crate::font::SERIF_BOLD_TTF),
            BoardFont::MonoBold => parse(&MONO, crate::font::MONO_BOLD_TTF),
        }
    }

    pub(super) fn width_factor(self) -> f32 {
        match self {
            BoardFont::SansBoldCondensed => 0.8,
            _ => 1.0,
        }
    }
}

/// How an arrow is drawn.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum ArrowStyle {
    /// A filled arrow: shaft half-width and head half-width as fractions of the glyph's
    /// half size.
    Solid {
        #[serde(serialize_with = "as_printed")]
        shaft: f32,
        #[serde(serialize_with = "as_printed")]
        head: f32,
    },
    /// A thin shaft with an open chevron head.
    Chevron,
    /// A solid arrow cut out of an ink disc.
    InDisc,
    /// A solid arrow cut out of an ink rounded square.
    InRoundedSquare,
    /// The typeface's own arrow characters (← ↑ → ↓ ↖ ↗ ↘ ↙).
    Character,
}

/// Everything that decides how one board looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoardStyle {
    pub layout: BoardLayout,
    pub scheme: ColourScheme,
    pub font: BoardFont,
    pub arrow: ArrowStyle,
    /// A smaller Malay line under each text line.
    pub bilingual: bool,
    /// "Back" drawn as a U-turn arrow instead of an arrow pointing down.
    pub u_turn_for_back: bool,
}

impl BoardStyle {
    /// The simulator's original board: white arrows left of white text on dark blue.
    pub fn classic() -> BoardStyle {
        BoardStyle {
            layout: BoardLayout::ArrowBeforeText,
            scheme: SCHEMES[0],
            font: BoardFont::SansBold,
            arrow: ArrowStyle::Solid {
                shaft: 0.18,
                head: 0.5,
            },
            bilingual: false,
            u_turn_for_back: false,
        }
    }

    /// A style drawn from `seed`: each choice uniform over its options.
    pub fn seeded(seed: u64) -> BoardStyle {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5349_474e_5354_594c);
        let layout = LAYOUTS[rng.random_range(0..LAYOUTS.len())];
        let scheme = SCHEMES[rng.random_range(0..SCHEMES.len())];
        let font = FONTS[rng.random_range(0..FONTS.len())];
        let arrow = match rng.random_range(0..6) {
            0 => ArrowStyle::Solid {
                shaft: 0.18,
                head: 0.5,
            },
            1 => ArrowStyle::Solid {
                shaft: rng.random_range(0.08..0.14),
                head: rng.random_range(0.36..0.46),
            },
            2 => ArrowStyle::Chevron,
            3 => ArrowStyle::InDisc,
            4 => ArrowStyle::InRoundedSquare,
            _ => ArrowStyle::Character,
        };
        BoardStyle {
            layout,
            scheme,
            font,
            arrow,
            bilingual: rng.random_bool(0.3),
            u_turn_for_back: rng.random_bool(0.5),
        }
    }

    /// The style of one sign of a floor plan: seeded by its id, so a sign looks the same
    /// from every viewpoint and in every run.
    pub fn for_sign(sign: &SignFeature) -> BoardStyle {
        BoardStyle::seeded(sign.id as u64)
    }
}

/// A translation of a place name into Malay, word by word, for bilingual boards; `None`
/// when no word of the name has one (the line would repeat the name).
pub fn translation(place: &str) -> Option<String> {
    const WORDS: [(&str, &str); 24] = [
        ("TOILETS", "TANDAS"),
        ("TOILET", "TANDAS"),
        ("LIFTS", "LIF"),
        ("LIFT", "LIF"),
        ("LOBBY", "LOBI"),
        ("TOWER", "MENARA"),
        ("EXIT", "KELUAR"),
        ("EMERGENCY", "KECEMASAN"),
        ("PHARMACY", "FARMASI"),
        ("CLINICS", "KLINIK"),
        ("CLINIC", "KLINIK"),
        ("WARDS", "WAD"),
        ("WARD", "WAD"),
        ("STAIRS", "TANGGA"),
        ("PARKING", "LETAK KERETA"),
        ("TAXI", "TEKSI"),
        ("STAND", "PERHENTIAN"),
        ("LIBRARY", "PERPUSTAKAAN"),
        ("CANTEEN", "KANTIN"),
        ("ENTRANCE", "PINTU MASUK"),
        ("VISITOR", "PELAWAT"),
        ("PASSENGER", "PENUMPANG"),
        ("INFORMATION", "MAKLUMAT"),
        ("HALL", "DEWAN"),
    ];
    let mut any = false;
    let words: Vec<String> = place
        .split_whitespace()
        .map(|w| {
            let up = w.to_uppercase();
            match WORDS.iter().find(|(en, _)| *en == up) {
                Some((_, ms)) => {
                    any = true;
                    ms.to_string()
                }
                None => up,
            }
        })
        .collect();
    any.then(|| words.join(" "))
}

/// An `f32` style parameter as it was written (0.18, not the 0.18000000715255737 its
/// widening to `f64` gives): to a thousandth, more than any style uses.
fn as_printed<S: serde::Serializer>(v: &f32, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64((f64::from(*v) * 1000.0).round() / 1000.0)
}
