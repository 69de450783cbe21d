//! Pictograms for symbol cues: a tile in one colour with the figure in another, one figure
//! per class a wayfinding reader knows (toilets, lift, stairs, ...).

use super::font;
use ab_glyph::PxScale;
use image::{Rgb, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_filled_rect_mut, draw_polygon_mut, draw_text_mut, text_size,
};
use imageproc::point::Point;
use imageproc::rect::Rect;

/// The pictograms boards carry for symbol cues, by the shape a reader would know.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pictogram {
    Toilet,
    Lift,
    Stairs,
    Wheelchair,
    Exit,
    Parking,
    Taxi,
    Train,
    /// A cross: emergency, first aid, pharmacy.
    Medical,
    Information,
    /// Anything else: a figure (a person, a place).
    Person,
}

impl Pictogram {
    pub const ALL: [Pictogram; 11] = [
        Pictogram::Toilet,
        Pictogram::Lift,
        Pictogram::Stairs,
        Pictogram::Wheelchair,
        Pictogram::Exit,
        Pictogram::Parking,
        Pictogram::Taxi,
        Pictogram::Train,
        Pictogram::Medical,
        Pictogram::Information,
        Pictogram::Person,
    ];

    /// The name a reader gives a symbol it recognises only by its class.
    pub fn class_name(self) -> &'static str {
        match self {
            Pictogram::Toilet => "TOILETS",
            Pictogram::Lift => "LIFT",
            Pictogram::Stairs => "STAIRS",
            Pictogram::Wheelchair => "WHEELCHAIR ACCESSIBILITY",
            Pictogram::Exit => "EXIT",
            Pictogram::Parking => "PARKING",
            Pictogram::Taxi => "TAXI",
            Pictogram::Train => "TRAIN",
            Pictogram::Medical => "FIRST AID",
            Pictogram::Information => "INFORMATION",
            Pictogram::Person => "PERSON",
        }
    }

    /// The pictogram for a symbol cue's place, by keyword ("TOILETS", "TAXI STAND",
    /// "LIFT LOBBY A", "MRT", ...).
    pub fn for_place(place: &str) -> Pictogram {
        let p = place.to_ascii_lowercase();
        let has = |words: &[&str]| words.iter().any(|w| p.contains(w));
        if has(&["toilet", "restroom", "washroom", "wc"]) {
            Pictogram::Toilet
        } else if has(&["lift", "elevator"]) {
            Pictogram::Lift
        } else if has(&["stair", "escalator"]) {
            Pictogram::Stairs
        } else if has(&["wheelchair", "accessib", "disabled"]) {
            Pictogram::Wheelchair
        } else if has(&["exit", "way out"]) {
            Pictogram::Exit
        } else if has(&["parking", "car park", "carpark"]) {
            Pictogram::Parking
        } else if has(&["taxi", "cab"]) {
            Pictogram::Taxi
        } else if has(&["mrt", "train", "metro", "rail", "subway"]) {
            Pictogram::Train
        } else if has(&["emergency", "first aid", "pharmacy", "clinic", "a&e"]) {
            Pictogram::Medical
        } else if has(&["information", "info"]) {
            Pictogram::Information
        } else {
            Pictogram::Person
        }
    }
}

/// A `tile`-coloured square with the pictogram in `ink`: symbols are pictures, not text.
/// `round` draws the tile as a disc instead of a square.
pub fn draw_pictogram(
    image: &mut RgbImage,
    pictogram: Pictogram,
    x: i32,
    cy: i32,
    size: i32,
    [tile_rgb, ink]: [Rgb<u8>; 2],
    round: bool,
) {
    let size = size.max(12);
    let top = cy - size / 2;
    let tile = Rect::at(x, top).of_size(size as u32, size as u32);
    if round {
        draw_filled_circle_mut(
            image,
            (x + size / 2, cy),
            (size as f32 * 0.62) as i32,
            tile_rgb,
        );
    } else {
        draw_filled_rect_mut(image, tile, tile_rgb);
    }
    let s = size as f32;
    // Points in tile units (0..1, y down) to pixels.
    let at = |u: f32, v: f32| Point::new(x + (u * s).round() as i32, top + (v * s).round() as i32);
    let rect = |image: &mut RgbImage, u: f32, v: f32, w: f32, h: f32| {
        let r = Rect::at(x + (u * s) as i32, top + (v * s) as i32)
            .of_size(((w * s) as u32).max(1), ((h * s) as u32).max(1));
        draw_filled_rect_mut(image, r, ink);
    };
    let dot = |image: &mut RgbImage, u: f32, v: f32, r: f32| {
        draw_filled_circle_mut(
            image,
            (x + (u * s) as i32, top + (v * s) as i32),
            ((r * s) as i32).max(1),
            ink,
        );
    };
    let polygon = |image: &mut RgbImage, pts: &[(f32, f32)]| {
        let points: Vec<Point<i32>> = pts.iter().map(|&(u, v)| at(u, v)).collect();
        // imageproc refuses a polygon whose first and last points coincide.
        if points.len() >= 3 && points.first() != points.last() {
            draw_polygon_mut(image, &points, ink);
        }
    };
    let person = |image: &mut RgbImage, u: f32| {
        dot(image, u, 0.22, 0.08);
        rect(image, u - 0.08, 0.33, 0.16, 0.32);
        rect(image, u - 0.08, 0.62, 0.06, 0.28);
        rect(image, u + 0.02, 0.62, 0.06, 0.28);
    };
    match pictogram {
        Pictogram::Toilet => {
            person(image, 0.28);
            dot(image, 0.72, 0.22, 0.08);
            polygon(image, &[(0.72, 0.32), (0.86, 0.7), (0.58, 0.7)]);
            rect(image, 0.49, 0.1, 0.02, 0.8);
        }
        Pictogram::Lift => {
            rect(image, 0.15, 0.1, 0.7, 0.05);
            rect(image, 0.15, 0.85, 0.7, 0.05);
            polygon(image, &[(0.5, 0.2), (0.72, 0.45), (0.28, 0.45)]);
            polygon(image, &[(0.28, 0.55), (0.72, 0.55), (0.5, 0.8)]);
        }
        Pictogram::Stairs => polygon(
            image,
            &[
                (0.1, 0.9),
                (0.1, 0.72),
                (0.3, 0.72),
                (0.3, 0.54),
                (0.5, 0.54),
                (0.5, 0.36),
                (0.7, 0.36),
                (0.7, 0.18),
                (0.9, 0.18),
                (0.9, 0.9),
            ],
        ),
        Pictogram::Wheelchair => {
            dot(image, 0.42, 0.15, 0.08);
            rect(image, 0.36, 0.26, 0.1, 0.3);
            rect(image, 0.36, 0.5, 0.34, 0.08);
            draw_filled_circle_mut(
                image,
                (x + (0.45 * s) as i32, top + (0.7 * s) as i32),
                (0.22 * s) as i32,
                ink,
            );
            draw_filled_circle_mut(
                image,
                (x + (0.45 * s) as i32, top + (0.7 * s) as i32),
                (0.14 * s) as i32,
                tile_rgb,
            );
        }
        Pictogram::Exit => {
            rect(image, 0.1, 0.1, 0.06, 0.8);
            rect(image, 0.1, 0.1, 0.4, 0.06);
            rect(image, 0.1, 0.84, 0.4, 0.06);
            rect(image, 0.4, 0.45, 0.3, 0.1);
            polygon(image, &[(0.68, 0.3), (0.92, 0.5), (0.68, 0.7)]);
        }
        Pictogram::Parking => draw_letter(image, "P", x, top, size, ink),
        Pictogram::Information => {
            dot(image, 0.5, 0.2, 0.1);
            rect(image, 0.38, 0.36, 0.24, 0.5);
        }
        Pictogram::Taxi => {
            polygon(image, &[(0.3, 0.3), (0.7, 0.3), (0.8, 0.48), (0.2, 0.48)]);
            rect(image, 0.08, 0.48, 0.84, 0.22);
            dot(image, 0.26, 0.74, 0.09);
            dot(image, 0.74, 0.74, 0.09);
            rect(image, 0.42, 0.18, 0.16, 0.08);
        }
        Pictogram::Train => {
            rect(image, 0.2, 0.1, 0.6, 0.62);
            draw_filled_rect_mut(
                image,
                Rect::at(x + (0.28 * s) as i32, top + (0.2 * s) as i32)
                    .of_size(((0.44 * s) as u32).max(1), ((0.2 * s) as u32).max(1)),
                tile_rgb,
            );
            rect(image, 0.22, 0.8, 0.12, 0.1);
            rect(image, 0.66, 0.8, 0.12, 0.1);
        }
        Pictogram::Medical => {
            rect(image, 0.38, 0.12, 0.24, 0.76);
            rect(image, 0.12, 0.38, 0.76, 0.24);
        }
        Pictogram::Person => person(image, 0.5),
    }
}

/// One letter filling a tile (the parking "P").
fn draw_letter(image: &mut RgbImage, letter: &str, x: i32, top: i32, size: i32, ink: Rgb<u8>) {
    let scale = PxScale::from(size as f32 * 0.95);
    let (w, _) = text_size(scale, font(), letter);
    let left = x + (size - w as i32) / 2;
    draw_text_mut(image, ink, left, top, scale, font(), letter);
}
