//! Drawing a sign board as a picture: a dark panel with one row per cue, an arrow glyph per
//! direction on the left and the place name in white (the bundled DejaVu Sans Bold), as
//! hospital and mall boards look. Symbol cues get a pictogram tile instead of text. The
//! simulator textures its boards with this, and VLM perception sends it as the sign crop.

use crate::cue::{Direction, Label};
use crate::floorplan::SignFeature;
use ab_glyph::{FontRef, PxScale};
use image::{ImageEncoder, Rgb, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_filled_rect_mut, draw_polygon_mut, draw_text_mut, text_size,
};
use imageproc::point::Point;
use imageproc::rect::Rect;
use std::sync::OnceLock;

mod arrow_glyphs;
pub(crate) mod effects;
mod painter;
mod pictogram;
pub mod styles;
pub use arrow_glyphs::{draw_arrow, draw_u_turn, drawn_angle_deg};
pub use painter::render_board_styled;
pub use pictogram::{draw_pictogram, Pictogram};
pub use styles::BoardStyle;

pub use crate::font::BUNDLED_FONT_TTF as FONT_TTF;

pub const PANEL_RGB: Rgb<u8> = Rgb([16, 46, 92]);
pub const INK_RGB: Rgb<u8> = Rgb([250, 250, 250]);

/// The bundled font, parsed once.
pub fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| match FontRef::try_from_slice(FONT_TTF) {
        Ok(font) => font,
        // The bytes are compiled in and checked by a unit test; failing here is a build
        // defect, not input.
        Err(e) => unreachable!("the bundled font does not parse: {e}"),
    })
}

/// Renders the board `width_px` wide, with the board's aspect ratio (at least one row's
/// height per cue so that text stays legible on crowded boards).
pub fn render_board(sign: &SignFeature, width_px: u32) -> RgbImage {
    let width_px = width_px.clamp(64, 4096);
    let [w_m, h_m] = sign.size_m;
    let aspect = if w_m > 0.0 && h_m > 0.0 {
        h_m / w_m
    } else {
        0.5
    };
    let rows = sign.cues.len().max(1) as u32;
    let min_row_px = (width_px / 10).max(24);
    let height_px = ((width_px as f64 * aspect).round() as u32)
        .max(rows * min_row_px)
        .min(4096);
    let mut image = RgbImage::from_pixel(width_px, height_px, PANEL_RGB);
    let margin = (height_px / rows / 8).max(2);
    let row_px = (height_px - 2 * margin) / rows;
    for (i, cue) in sign.cues.iter().enumerate() {
        let top = margin + i as u32 * row_px;
        let glyph = (row_px as f32 * 0.72) as i32;
        let mut x = margin as i32 * 2;
        let cy = (top + row_px / 2) as i32;
        for d in cue.dir.iter() {
            draw_direction(&mut image, d, x + glyph / 2, cy, glyph);
            x += glyph + glyph / 4;
        }
        x += glyph / 4;
        match cue.label {
            Label::Text => {
                let available = width_px as i32 - x - margin as i32 * 2;
                draw_fitted_text(&mut image, &cue.place, x, top as i32, row_px, available);
            }
            Label::Symbol => draw_pictogram(
                &mut image,
                Pictogram::for_place(&cue.place),
                x,
                cy,
                glyph,
                [INK_RGB, PANEL_RGB],
                false,
            ),
        }
    }
    if sign.occlusion > 0.0 {
        // Something in front hides the board's lower part: a flat dark shape, as a
        // person's shoulders or a trolley look against a lit board.
        let hidden = (height_px as f64 * sign.occlusion.clamp(0.0, 0.9)).round() as u32;
        if hidden > 0 {
            let occluder = Rect::at(0, (height_px - hidden) as i32).of_size(width_px, hidden);
            draw_filled_rect_mut(&mut image, occluder, OCCLUDER_RGB);
        }
    }
    image
}

/// The colour of what stands in front of an occluded board.
pub const OCCLUDER_RGB: Rgb<u8> = Rgb([58, 54, 50]);

/// PNG bytes of an image (what the VLM client sends).
pub fn png_bytes(image: &RgbImage) -> Vec<u8> {
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    // Writing to a Vec cannot fail for a well-formed RGB buffer.
    let _ = encoder.write_image(
        image.as_raw(),
        image.width(),
        image.height(),
        image::ExtendedColorType::Rgb8,
    );
    out
}

fn draw_fitted_text(
    image: &mut RgbImage,
    text: &str,
    x: i32,
    top: i32,
    row_px: u32,
    available: i32,
) {
    let font = font();
    let mut scale = row_px as f32 * 0.62;
    let (mut w, _) = text_size(PxScale::from(scale), font, text);
    if available > 8 && w as i32 > available {
        scale *= available as f32 / w as f32;
        w = text_size(PxScale::from(scale), font, text).0;
    }
    let _ = w;
    let y = top + ((row_px as f32 - scale) / 2.0) as i32;
    draw_text_mut(image, INK_RGB, x, y, PxScale::from(scale), font, text);
}

/// An arrow glyph centred at (cx, cy), `size` px across. Floor and ceiling arrows are drawn
/// as the plain arrow plus a bar at the end they point to.
fn draw_direction(image: &mut RgbImage, direction: Direction, cx: i32, cy: i32, size: i32) {
    let angle_deg = match direction {
        Direction::Locational => {
            draw_filled_circle_mut(image, (cx, cy), size / 4, INK_RGB);
            return;
        }
        Direction::Down => 180.0,
        Direction::DownLeft => 135.0,
        Direction::DownRight => -135.0,
        Direction::Up => 0.0,
        planar => planar.navigation_offset_deg().unwrap_or(0.0),
    };
    // Sign frame: 0 = straight = up in the image, counter-clockwise positive.
    let theta = (angle_deg as f32).to_radians();
    let (ux, uy) = (-theta.sin(), -theta.cos());
    let (px, py) = (-uy, ux);
    let s = size as f32 / 2.0;
    // Arrow outline in (along, across) units of s: shaft then head.
    let outline = [
        (-0.9, -0.18),
        (0.1, -0.18),
        (0.1, -0.5),
        (0.9, 0.0),
        (0.1, 0.5),
        (0.1, 0.18),
        (-0.9, 0.18),
    ];
    let points: Vec<Point<i32>> = outline
        .iter()
        .map(|(a, c)| {
            Point::new(
                (cx as f32 + s * (a * ux + c * px)).round() as i32,
                (cy as f32 + s * (a * uy + c * py)).round() as i32,
            )
        })
        .collect();
    draw_polygon_mut(image, &points, INK_RGB);
    if matches!(
        direction,
        Direction::Down | Direction::DownLeft | Direction::DownRight | Direction::Up
    ) {
        let bar = Rect::at(
            cx - size / 2,
            if direction == Direction::Up {
                cy - size / 2 - 3
            } else {
                cy + size / 2
            },
        )
        .of_size(size.max(1) as u32, 3);
        draw_filled_rect_mut(image, bar, INK_RGB);
    }
}

/// Id of the first door plate `sim::plates::door_plates` makes (clear of any floor plan's signs).
pub const DOOR_PLATE_ID_BASE: i64 = 9_000_000_000;
/// A door plate's size, `[width, height]` metres (a room plate's, 0.3-0.45 m wide). A
/// 0.8 m plate hung 0.6 m beside a door reached past the frame's edge of a 90 degree
/// camera looking square at it from the corridor's middle: the rendered camera saw it
/// cut and never read it.
pub const DOOR_PLATE_SIZE_M: [f64; 2] = [0.45, 0.2];

/// A door plate as a board: one line of text, no arrow, [`DOOR_PLATE_SIZE_M`], its centre
/// `height_m` up at `at_m` on `level`, facing `facing_deg`.
pub fn plate_board(
    id: i64,
    at_m: [f64; 2],
    level: i64,
    facing_deg: f64,
    text: &str,
    height_m: f64,
) -> SignFeature {
    SignFeature {
        id,
        x_m: at_m[0],
        y_m: at_m[1],
        level,
        facing_deg,
        cues: vec![crate::cue::Cue {
            place: text.to_string(),
            label: Label::Text,
            dir: crate::cue::Directions(Vec::new()),
        }],
        size_m: DOOR_PLATE_SIZE_M,
        height_m,
        reading: None,
        source: None,
        occlusion: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::{Cue, Directions};

    fn board(cues: Vec<Cue>) -> SignFeature {
        SignFeature {
            id: 1,
            x_m: 0.0,
            y_m: 0.0,
            level: 0,
            facing_deg: 0.0,
            cues,
            size_m: [1.2, 0.6],
            height_m: 2.0,
            reading: None,
            source: None,
            occlusion: 0.0,
        }
    }

    #[test]
    fn an_occluded_board_hides_its_lower_lines() {
        let mut sign = board(vec![
            Cue::text("TOWER A", Direction::Left),
            Cue::text("TOWER B", Direction::Right),
            Cue::text("CLINICS", Direction::Straight),
            Cue::text("WARDS", Direction::Back),
        ]);
        let clear = render_board(&sign, 400);
        sign.occlusion = 0.5;
        let hidden = render_board(&sign, 400);
        let h = hidden.height();
        let occluded_rows = (0..h)
            .filter(|&y| (0..hidden.width()).all(|x| *hidden.get_pixel(x, y) == OCCLUDER_RGB))
            .count() as u32;
        assert!(
            (h / 2 - 2..=h / 2 + 2).contains(&occluded_rows),
            "{occluded_rows} of {h}"
        );
        // The top half is untouched.
        for y in 0..h / 2 - 2 {
            for x in 0..hidden.width() {
                assert_eq!(hidden.get_pixel(x, y), clear.get_pixel(x, y));
            }
        }
    }

    #[test]
    fn every_pictogram_is_its_own_shape_on_a_white_tile() {
        let kinds = [
            ("TOILETS", Pictogram::Toilet),
            ("LIFT LOBBY A", Pictogram::Lift),
            ("STAIRS", Pictogram::Stairs),
            ("WHEELCHAIR ACCESSIBILITY", Pictogram::Wheelchair),
            ("EXIT", Pictogram::Exit),
            ("CAR PARK", Pictogram::Parking),
            ("TAXI STAND", Pictogram::Taxi),
            ("MRT", Pictogram::Train),
            ("EMERGENCY", Pictogram::Medical),
            ("INFORMATION", Pictogram::Information),
            ("CINEMA", Pictogram::Person),
        ];
        let mut tiles: Vec<Vec<u8>> = Vec::new();
        for (place, kind) in kinds {
            assert_eq!(Pictogram::for_place(place), kind, "{place}");
            let mut image = RgbImage::from_pixel(64, 64, PANEL_RGB);
            draw_pictogram(&mut image, kind, 0, 32, 64, [INK_RGB, PANEL_RGB], false);
            let inked = image.pixels().filter(|p| **p == PANEL_RGB).count();
            let white = image.pixels().filter(|p| **p == INK_RGB).count();
            // A figure on a tile: neither a blank white box nor a filled one.
            assert!(
                inked > 64 * 64 / 12 && white > 64 * 64 / 5,
                "{kind:?}: {inked} ink and {white} white pixels"
            );
            let tile: Vec<u8> = image.pixels().map(|p| u8::from(*p == PANEL_RGB)).collect();
            for (other, earlier) in kinds.iter().zip(&tiles) {
                let differ = tile.iter().zip(earlier).filter(|(a, b)| a != b).count();
                assert!(
                    differ > 150,
                    "{kind:?} looks like {:?} ({differ} pixels differ)",
                    other.1
                );
            }
            tiles.push(tile);
        }
    }

    #[test]
    fn boards_render_text_rows_and_arrows_in_ink() {
        let _ = font();
        let sign = board(vec![
            Cue::text("TOWER B", Direction::Right),
            Cue {
                place: "TOILET".into(),
                label: Label::Symbol,
                dir: Directions(vec![Direction::Left, Direction::Straight]),
            },
            Cue::text("YOU ARE HERE", Direction::Locational),
        ]);
        let image = render_board(&sign, 600);
        assert_eq!(image.width(), 600);
        assert!(image.height() >= 3 * 60);
        let ink = image
            .pixels()
            .filter(|p| p.0[0] > 200 && p.0[2] > 200)
            .count();
        let share = ink as f64 / (image.width() * image.height()) as f64;
        assert!(share > 0.03 && share < 0.5, "ink share {share}");
        let png = png_bytes(&image);
        assert_eq!(&png[1..4], b"PNG");
        // Same board, same picture: the VLM cache and replay key on these bytes.
        assert_eq!(png, png_bytes(&render_board(&sign, 600)));
    }
}
