//! Arrow glyphs in every form the varied boards use: solid (thick or thin), an open
//! chevron, cut out of a disc or a rounded square, the typeface's own arrow characters,
//! and the U-turn for "back". Floor and ceiling arrows get a bar at the end they point to.

use super::styles::{ArrowStyle, BoardStyle};
use crate::cue::Direction;
use ab_glyph::{Font, PxScale};
use image::{Rgb, RgbImage};
use imageproc::drawing::{
    draw_filled_circle_mut, draw_filled_rect_mut, draw_polygon_mut, draw_text_mut,
};
use imageproc::point::Point;
use imageproc::rect::Rect;

/// The angle an arrow for `direction` is drawn at: degrees counter-clockwise from "up" in
/// the image. Floor and ceiling arrows are drawn as their planar arrow with a bar.
pub fn drawn_angle_deg(direction: Direction) -> Option<f32> {
    Some(match direction {
        Direction::Locational => return None,
        Direction::Down => 180.0,
        Direction::DownLeft => 135.0,
        Direction::DownRight => -135.0,
        Direction::Up => 0.0,
        planar => planar.navigation_offset_deg().unwrap_or(0.0) as f32,
    })
}

/// Draws one arrow centred at (cx, cy), `size` px across.
pub fn draw_arrow(
    image: &mut RgbImage,
    direction: Direction,
    cx: f32,
    cy: f32,
    size: f32,
    style: &BoardStyle,
) {
    let Some(angle_deg) = drawn_angle_deg(direction) else {
        draw_filled_circle_mut(
            image,
            (cx as i32, cy as i32),
            (size / 4.0) as i32,
            style.scheme.ink,
        );
        return;
    };
    let [ink, panel] = [style.scheme.ink, style.scheme.panel];
    let floor_bar = matches!(
        direction,
        Direction::Down | Direction::DownLeft | Direction::DownRight | Direction::Up
    );
    let u_turn = direction == Direction::Back && style.u_turn_for_back;
    match style.arrow {
        _ if u_turn => draw_u_turn(image, cx, cy, size, ink),
        ArrowStyle::Solid { shaft, head } => {
            solid_arrow(image, angle_deg, cx, cy, size, shaft, head, ink)
        }
        ArrowStyle::Chevron => chevron_arrow(image, angle_deg, cx, cy, size, ink),
        ArrowStyle::InDisc => {
            draw_filled_circle_mut(
                image,
                (cx.round() as i32, cy.round() as i32),
                (size / 2.0) as i32,
                ink,
            );
            solid_arrow(image, angle_deg, cx, cy, size * 0.66, 0.2, 0.55, panel);
        }
        ArrowStyle::InRoundedSquare => {
            rounded_square(image, cx, cy, size, ink);
            solid_arrow(image, angle_deg, cx, cy, size * 0.66, 0.2, 0.55, panel);
        }
        ArrowStyle::Character => {
            if !character_arrow(image, angle_deg, cx, cy, size, style) {
                solid_arrow(image, angle_deg, cx, cy, size, 0.18, 0.5, ink);
            }
        }
    }
    if floor_bar {
        let top = if direction == Direction::Up {
            cy - size / 2.0 - 4.0
        } else {
            cy + size / 2.0 + 1.0
        };
        let bar = Rect::at((cx - size / 2.0).round() as i32, top.round() as i32)
            .of_size(size.max(1.0) as u32, 3);
        draw_filled_rect_mut(image, bar, ink);
    }
}

/// Points in (along, across) arrow units of half the size, turned to `angle_deg`.
fn turned(points: &[(f32, f32)], angle_deg: f32, cx: f32, cy: f32, half: f32) -> Vec<Point<i32>> {
    let theta = angle_deg.to_radians();
    let (ux, uy) = (-theta.sin(), -theta.cos());
    let (px, py) = (-uy, ux);
    let mut out: Vec<Point<i32>> = points
        .iter()
        .map(|(a, c)| {
            Point::new(
                (cx + half * (a * ux + c * px)).round() as i32,
                (cy + half * (a * uy + c * py)).round() as i32,
            )
        })
        .collect();
    out.dedup();
    // imageproc refuses a polygon whose first and last points coincide.
    if out.len() > 1 && out.first() == out.last() {
        out.pop();
    }
    out
}

fn polygon(image: &mut RgbImage, points: &[Point<i32>], ink: Rgb<u8>) {
    if points.len() >= 3 {
        draw_polygon_mut(image, points, ink);
    }
}

#[allow(clippy::too_many_arguments)]
fn solid_arrow(
    image: &mut RgbImage,
    angle_deg: f32,
    cx: f32,
    cy: f32,
    size: f32,
    shaft: f32,
    head: f32,
    ink: Rgb<u8>,
) {
    let outline = [
        (-0.9, -shaft),
        (0.1, -shaft),
        (0.1, -head),
        (0.9, 0.0),
        (0.1, head),
        (0.1, shaft),
        (-0.9, shaft),
    ];
    polygon(image, &turned(&outline, angle_deg, cx, cy, size / 2.0), ink);
}

fn chevron_arrow(image: &mut RgbImage, angle_deg: f32, cx: f32, cy: f32, size: f32, ink: Rgb<u8>) {
    let t = 0.09;
    let half = size / 2.0;
    let shaft = [(-0.9, -t), (0.8, -t), (0.8, t), (-0.9, t)];
    polygon(image, &turned(&shaft, angle_deg, cx, cy, half), ink);
    // Each arm of the open head as a quad from the tip back to its outer end.
    for side in [-1.0f32, 1.0] {
        let arm = [
            (0.92, 0.0),
            (0.3, side * 0.55),
            (0.16, side * 0.45),
            (0.7, 0.0),
        ];
        polygon(image, &turned(&arm, angle_deg, cx, cy, half), ink);
    }
}

fn rounded_square(image: &mut RgbImage, cx: f32, cy: f32, size: f32, ink: Rgb<u8>) {
    let half = size / 2.0;
    let r = size * 0.18;
    let (x0, y0) = ((cx - half).round() as i32, (cy - half).round() as i32);
    let s = size.round() as u32;
    let ri = r.round() as i32;
    draw_filled_rect_mut(
        image,
        Rect::at(x0 + ri, y0).of_size(s.saturating_sub(2 * ri as u32).max(1), s.max(1)),
        ink,
    );
    draw_filled_rect_mut(
        image,
        Rect::at(x0, y0 + ri).of_size(s.max(1), s.saturating_sub(2 * ri as u32).max(1)),
        ink,
    );
    for (dx, dy) in [
        (ri, ri),
        (s as i32 - ri - 1, ri),
        (ri, s as i32 - ri - 1),
        (s as i32 - ri - 1, s as i32 - ri - 1),
    ] {
        draw_filled_circle_mut(image, (x0 + dx, y0 + dy), ri, ink);
    }
}

/// A U-turn: a shaft up the right, a half ring over the top, and a head pointing down on
/// the left.
pub fn draw_u_turn(image: &mut RgbImage, cx: f32, cy: f32, size: f32, ink: Rgb<u8>) {
    let s = size / 2.0;
    let (outer, inner) = (0.5 * s, 0.22 * s);
    let ring_cy = cy - 0.25 * s;
    let mid = (outer + inner) / 2.0;
    // Half ring from the right (angle 0) over the top to the left (angle pi).
    let mut ring: Vec<Point<i32>> = Vec::new();
    let steps = 16;
    for i in 0..=steps {
        let a = std::f32::consts::PI * i as f32 / steps as f32;
        ring.push(Point::new(
            (cx + outer * a.cos()).round() as i32,
            (ring_cy - outer * a.sin()).round() as i32,
        ));
    }
    for i in (0..=steps).rev() {
        let a = std::f32::consts::PI * i as f32 / steps as f32;
        ring.push(Point::new(
            (cx + inner * a.cos()).round() as i32,
            (ring_cy - inner * a.sin()).round() as i32,
        ));
    }
    ring.dedup();
    if ring.first() == ring.last() {
        ring.pop();
    }
    polygon(image, &ring, ink);
    // The right leg, down to the bottom.
    let leg = Rect::at((cx + inner).round() as i32, ring_cy.round() as i32).of_size(
        (outer - inner).round().max(1.0) as u32,
        (0.95 * s).round().max(1.0) as u32,
    );
    draw_filled_rect_mut(image, leg, ink);
    // The head on the left, pointing down.
    let head = [
        Point::new((cx - mid - 0.42 * s).round() as i32, ring_cy.round() as i32),
        Point::new((cx - mid + 0.42 * s).round() as i32, ring_cy.round() as i32),
        Point::new(
            (cx - mid).round() as i32,
            (ring_cy + 0.75 * s).round() as i32,
        ),
    ];
    polygon(image, &head, ink);
}

/// The font's arrow character nearest `angle_deg` (it has eight); false when the font
/// has no such glyph.
fn character_arrow(
    image: &mut RgbImage,
    angle_deg: f32,
    cx: f32,
    cy: f32,
    size: f32,
    style: &BoardStyle,
) -> bool {
    use ab_glyph::ScaleFont;
    let sector = ((angle_deg.rem_euclid(360.0) + 22.5) / 45.0) as usize % 8;
    // Counter-clockwise from up.
    let c = ['↑', '↖', '←', '↙', '↓', '↘', '→', '↗'][sector];
    let face = style.font.face();
    let id = face.glyph_id(c);
    if id.0 == 0 {
        return false;
    }
    let scale = PxScale::from(size * 1.2);
    // draw_text_mut puts the glyph's origin at (x, y + ascent): centre its ink box.
    let ascent = face.as_scaled(scale).ascent();
    let Some(outline) =
        face.outline_glyph(id.with_scale_and_position(scale, ab_glyph::point(0.0, ascent)))
    else {
        return false;
    };
    let b = outline.px_bounds();
    let (dx, dy) = (b.min.x + b.width() / 2.0, b.min.y + b.height() / 2.0);
    draw_text_mut(
        image,
        style.scheme.ink,
        (cx - dx).round() as i32,
        (cy - dy).round() as i32,
        scale,
        face,
        &c.to_string(),
    );
    true
}
