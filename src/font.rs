//! The bundled font (DejaVu Sans Bold, Bitstream Vera licence: `assets/fonts/`). Boards in
//! the simulator are printed with it, and pictures' text is drawn with it, so no output
//! depends on the fonts a machine happens to have.

pub const BUNDLED_FONT_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSans-Bold.ttf");

/// More DejaVu faces (same licence file), so that varied sign boards
/// ([`crate::board_drawing::styles`]) are not all printed in one typeface.
pub const SANS_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");
pub const SERIF_BOLD_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSerif-Bold.ttf");
pub const MONO_BOLD_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSansMono-Bold.ttf");

/// The bundled font did not load (a broken build: it is compiled in).
#[cfg(feature = "plots")]
#[derive(Clone, Copy, Debug, thiserror::Error)]
#[error("the bundled font is not a valid TrueType font")]
pub struct BadBundledFont;

/// Registers the bundled font as plotters' `sans-serif`, once per process. Plotters looks
/// fonts up by name for every text it lays out (SVG included), and without a registered
/// font a PNG has no text at all.
#[cfg(feature = "plots")]
pub fn register_for_plots() -> Result<(), BadBundledFont> {
    static REGISTERED: std::sync::OnceLock<Result<(), BadBundledFont>> = std::sync::OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(
            "sans-serif",
            plotters::style::FontStyle::Normal,
            BUNDLED_FONT_TTF,
        )
        .map_err(|_| BadBundledFont)
    })
}
