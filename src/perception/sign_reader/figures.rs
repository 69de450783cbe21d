//! Which marks of a crop are arrows and which are pictograms: shapes about a line's
//! size that are no letter of a line of text, tried largest first (a tile or a disc
//! claims the figure cut out of it before the figure is taken for a shape of its own):
//! U-turns, plain arrows, badges (one figure cut out of a disc or square), pictogram
//! tiles, and the figure a tile's own threshold shows ([`super::tiles`], read by its
//! shaft where it has one, [`super::shaft`]). Floor and ceiling bars beside an arrow
//! turn it into a floor or ceiling arrow.

use super::arrows::{self, Shape};
use super::marks::{Mark, MarkMap};
use super::{height, inside, panel_of_box, shaft, symbols, tiles};
use super::{ArrowItem, Figure, Item, TextItem};
use crate::board_drawing::Pictogram;
use crate::cue::Direction;
use image::RgbImage;

/// A figure matching a pictogram this well is that pictogram, even when it is as
/// symmetric as an arrow (stairs, a car).
const STRONG_PICTOGRAM_IOU: f32 = 0.72;
/// A figure matching a pictogram less well than this is no clear pictogram: an arrow
/// read from it is taken instead.
const CLEAR_PICTOGRAM_IOU: f32 = 0.6;
/// A tile's figure is read as an arrow only where it is one piece: its largest piece at
/// least this share of the figure's pixels.
const ONE_PIECE_SHARE: f32 = 0.85;

/// The arrows and pictograms among the crop's marks, given its lines of text and their
/// median height.
pub(super) fn find(
    crop: &RgbImage,
    map: &MarkMap,
    texts: &[TextItem],
    line_h: f32,
) -> (Vec<ArrowItem>, Vec<Item>) {
    // Marks that may be arrows or pictograms: not panels, about a line's size, and not
    // letters of a line of text.
    let is_letter = |m: &Mark| {
        texts.iter().any(|t| {
            inside(&t.bbox, m.centroid[0], m.centroid[1], 1.0)
                && (m.height() as f32) < 1.4 * height(&t.bbox)
        })
    };
    let mut arrow_items: Vec<ArrowItem> = Vec::new();
    let mut symbols: Vec<Item> = Vec::new();
    let mut used_holes = std::collections::BTreeSet::new();
    let mut candidates: Vec<&Mark> = map
        .marks
        .iter()
        .filter(|m| m.area_px >= 30 && !m.panel)
        .filter(|m| {
            let size = m.width().max(m.height()) as f32;
            size >= 0.45 * line_h && size <= 6.0 * line_h
        })
        .collect();
    // Largest first, so that a tile or a disc claims the figure cut out of it before the
    // figure is taken for a shape of its own.
    candidates.sort_by_key(|m| std::cmp::Reverse(m.area_px));
    for m in &candidates {
        if used_holes.contains(&m.id) || is_letter(m) {
            continue;
        }
        let mask = map.mask(m);
        let shape = Shape {
            width: m.width(),
            height: m.height(),
            mask: &mask,
        };
        let bbox = m.bbox_f32();
        let panel = panel_of_box(map, &bbox);
        let holes = map.holes(m);
        tracing::debug!(
            "mark {} {:?} light {} area {} panel {panel}, {} holes",
            m.id,
            m.bbox,
            m.light,
            m.area_px,
            holes.len()
        );
        let box_area = (m.width() * m.height()).max(1) as f32;
        let aspect = m.width() as f32 / m.height().max(1) as f32;
        let holes_total: u32 = holes.iter().map(|h| h.area_px).sum();
        // A tile: a filled square (or disc) with something on it. It is never an arrow
        // itself, however its holes make it look; its figure may be.
        let tile_like = !holes.is_empty()
            && (0.7..=1.45).contains(&aspect)
            && (m.area_px + holes_total) as f32 / box_area > 0.75;
        // The tile's figure as its own cuts see it, found once for the three rules below.
        let tile_fit = tile_arrow(crop, m, tile_like);
        // A U-turn (no axis of symmetry, but arrow-like ends) first, on shapes with no
        // holes; then arrows.
        if holes.is_empty() {
            if let Some(score) = arrows::u_turn(&shape) {
                arrow_items.push(ArrowItem::new(Direction::Back, score, bbox, panel));
                continue;
            }
        }
        if !tile_like {
            if let Some(fit) = shape.arrow() {
                arrow_items.push(ArrowItem::from_fit(&fit, bbox, panel));
                continue;
            }
        }
        let big: Vec<&&Mark> = holes
            .iter()
            .filter(|h| h.area_px as f32 > 0.04 * box_area)
            .collect();
        // A badge: one figure cut out of a disc or square (a pictogram has several
        // pieces, or one with others beside it).
        if big.len() == 1
            && (0.6..=1.6).contains(&aspect)
            && holes_total as f32 <= 1.1 * big[0].area_px as f32
        {
            let hole = big[0];
            let hole_mask = map.mask(hole);
            let hole_shape = Shape {
                width: hole.width(),
                height: hole.height(),
                mask: &hole_mask,
            };
            let fit = shaft::turned_by_shaft(hole_shape.arrow_with(0.8, 1.15), &hole_shape);
            // A one-piece pictogram (stairs, a cross) can be as symmetric as an arrow:
            // a clean arrow wins, then a clear pictogram, then a rough arrow.
            let pictogram =
                classify_tile(map, m, &holes).filter(|(_, iou)| *iou >= CLEAR_PICTOGRAM_IOU);
            let clean = fit.is_some_and(|f| f.symmetry >= 0.88);
            match (fit, pictogram) {
                (_, Some((p, iou))) if !clean || iou >= STRONG_PICTOGRAM_IOU => {
                    used_holes.extend(holes.iter().map(|h| h.id));
                    symbols.push(Item {
                        figure: Figure::Symbol(p, iou),
                        bbox,
                        panel,
                    });
                    continue;
                }
                (Some(fit), _) => {
                    // The hole may be a piece of a blurred figure (an arrow's head
                    // without its shaft): the tile's own cuts see it whole, and the
                    // more symmetric of the two is the arrow.
                    // A way its shaft says beats one from the wider end alone.
                    let fit = match tile_fit {
                        Some(t) if t.symmetry > fit.symmetry || (t.by_shaft && !fit.by_shaft) => t,
                        _ => fit,
                    };
                    used_holes.insert(hole.id);
                    arrow_items.push(ArrowItem::from_fit(&fit, bbox, panel));
                    continue;
                }
                _ => {}
            }
        }
        let holes_area: u32 = holes.iter().map(|h| h.area_px).sum();
        let fill = (m.area_px + holes_area) as f32 / box_area;
        tracing::debug!(
            "mark {}: {} holes, area {holes_area}, fill {fill:.2}, aspect {aspect:.2}",
            m.id,
            holes.len()
        );
        if !holes.is_empty()
            && (0.7..=1.45).contains(&aspect)
            && fill > 0.6
            && holes_area as f32 > 0.05 * box_area
        {
            // A near-perfect arrow (at the tile's own cuts) wins over a pictogram that
            // is no clear match: an up arrow on a tile is a rough person, while a
            // wheelchair is a rough arrow (symmetry about 0.9).
            let clean_arrow = tile_fit.filter(|f| f.symmetry >= 0.95);
            if let Some((p, iou)) = classify_tile(map, m, &holes)
                .filter(|(_, iou)| clean_arrow.is_none() || *iou >= CLEAR_PICTOGRAM_IOU)
            {
                used_holes.extend(holes.iter().map(|h| h.id));
                symbols.push(Item {
                    figure: Figure::Symbol(p, iou),
                    bbox,
                    panel,
                });
                continue;
            }
        }
        // The figure as the tile's own threshold sees it: a blurred thin arrow that the
        // crop's threshold broke into pieces, or left in none (see `tiles`).
        // Pictograms were looked for above: a figure that is none of them and an arrow
        // at one of the tile's cuts is that arrow.
        if let Some(fit) = tile_fit {
            tracing::debug!("mark {}: tile figure {fit:?}", m.id);
            used_holes.extend(holes.iter().map(|h| h.id));
            arrow_items.push(ArrowItem::from_fit(&fit, bbox, panel));
            continue;
        }
    }
    // Floor and ceiling bars turn down/up-pointing arrows into floor/ceiling arrows.
    let bars: Vec<&Mark> = candidates
        .iter()
        .copied()
        .chain(
            map.marks
                .iter()
                .filter(|m| m.area_px >= 10 && !m.panel && m.height() <= 6),
        )
        .filter(|m| m.width() >= 3 * m.height().max(1))
        .collect();
    for a in arrow_items.iter_mut() {
        let (w, h) = (a.bbox[2] - a.bbox[0], height(&a.bbox));
        let near = |below: bool| {
            bars.iter().any(|b| {
                let bb = b.bbox_f32();
                let overlap = bb[0] < a.bbox[2] && bb[2] > a.bbox[0];
                let wide = (bb[2] - bb[0]) >= 0.6 * w && (bb[2] - bb[0]) <= 1.8 * w;
                let thin = height(&bb) <= 0.25 * h;
                let placed = if below {
                    bb[1] >= a.bbox[3] - 2.0 && bb[1] <= a.bbox[3] + 0.35 * h
                } else {
                    bb[3] <= a.bbox[1] + 2.0 && bb[3] >= a.bbox[1] - 0.35 * h
                };
                overlap && wide && thin && placed
            })
        };
        a.direction = match a.direction {
            Direction::Back if near(true) => Direction::Down,
            Direction::BackLeft if near(true) => Direction::DownLeft,
            Direction::BackRight if near(true) => Direction::DownRight,
            Direction::Straight if near(false) => Direction::Up,
            d => d,
        };
    }
    (arrow_items, symbols)
}

/// The arrow a tile's figure is, as the tile's own cuts see it (`tiles`), if the mark is
/// a tile and the figure at one of the cuts one piece and a clean arrow: the first such
/// cut, Otsu's before the deeper ones (a cut nearer the ink can leave a shaft without its
/// head).
fn tile_arrow(crop: &RgbImage, tile: &Mark, tile_like: bool) -> Option<arrows::ArrowFit> {
    if !tile_like {
        return None;
    }
    tiles::figures_on(crop, tile)
        .iter()
        .filter(|figure| figure.whole_share >= ONE_PIECE_SHARE)
        .find_map(|figure| {
            let shape = Shape {
                width: figure.width,
                height: figure.height,
                mask: &figure.mask,
            };
            let fit = shaft::figure_arrow(&shape, 0.85);
            tracing::trace!(
                "tile {:?}: figure {}x{}, {fit:?}\n{}",
                tile.bbox,
                figure.width,
                figure.height,
                shape.picture()
            );
            fit
        })
}

/// The pictogram a tile shows: its holes as the figure, over the tile's box.
fn classify_tile(map: &MarkMap, tile: &Mark, holes: &[&Mark]) -> Option<(Pictogram, f32)> {
    let [x0, y0, x1, y1] = tile.bbox;
    let hole_ids: std::collections::BTreeSet<u32> = holes.iter().map(|h| h.id).collect();
    let mut figure = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
    for y in y0..y1 {
        for x in x0..x1 {
            figure.push(hole_ids.contains(&map.ids[(y * map.width + x) as usize]));
        }
    }
    symbols::classify(&Shape {
        width: x1 - x0,
        height: y1 - y0,
        mask: &figure,
    })
}
