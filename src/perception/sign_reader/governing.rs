//! Layout rules 1 and 2 (see [`super`]): which arrows govern a line. An arrow on a
//! line's row, beside it with nothing between, governs it (a big arrow reaches the lines
//! within about its size); a line with none takes the nearest arrow above it in its
//! panel that is on no line's row and overlaps it sideways (an arrow heading a column).

use super::{centre_x, centre_y, height};
use super::{ArrowItem, Figure, Item};

/// For each item, the indices of the arrows that govern it by rules 1 and 2; marks the
/// arrows found on a line's row.
pub(super) fn rules_1_and_2(
    items: &[Item],
    arrow_items: &mut [ArrowItem],
    line_h: f32,
) -> Vec<Vec<usize>> {
    // Rule 1: arrows on a line's row.
    let mut governed: Vec<Vec<usize>> = vec![Vec::new(); items.len()];
    for (i, item) in items.iter().enumerate() {
        let b = item.bbox;
        let h = height(&b);
        let on_row = |a: &ArrowItem| {
            let size = (a.bbox[2] - a.bbox[0]).max(height(&a.bbox));
            // A big arrow beside a block of lines governs the lines within about its
            // size above and below it (a panel's one arrow).
            let big_reach =
                size >= 1.3 * h && (centre_y(&b) - centre_y(&a.bbox)).abs() <= 0.85 * size;
            a.panel == item.panel
                && ((centre_y(&a.bbox) >= b[1] - 0.25 * h && centre_y(&a.bbox) <= b[3] + 0.25 * h)
                    || (centre_y(&b) >= a.bbox[1] && centre_y(&b) <= a.bbox[3])
                    || big_reach)
        };
        let between_clear = |a: &ArrowItem| {
            let (lo, hi) = if a.bbox[2] <= b[0] + 0.3 * h {
                (a.bbox[2], b[0])
            } else {
                (b[2], a.bbox[0])
            };
            !items.iter().enumerate().any(|(j, o)| {
                j != i
                    && o.panel == item.panel
                    && centre_x(&o.bbox) > lo
                    && centre_x(&o.bbox) < hi
                    && centre_y(&o.bbox) > b[1] - 0.5 * h
                    && centre_y(&o.bbox) < b[3] + 0.5 * h
            })
        };
        let left: Vec<usize> = arrow_items
            .iter()
            .enumerate()
            .filter(|(_, a)| on_row(a) && a.bbox[2] <= b[0] + 0.3 * h && between_clear(a))
            .map(|(k, _)| k)
            .collect();
        let right: Vec<usize> = arrow_items
            .iter()
            .enumerate()
            .filter(|(_, a)| on_row(a) && a.bbox[0] >= b[2] - 0.3 * h && between_clear(a))
            .map(|(k, _)| k)
            .collect();
        let gap_left = left
            .iter()
            .map(|&k| b[0] - arrow_items[k].bbox[2])
            .fold(f32::INFINITY, f32::min);
        let gap_right = right
            .iter()
            .map(|&k| arrow_items[k].bbox[0] - b[2])
            .fold(f32::INFINITY, f32::min);
        governed[i] = if gap_left <= gap_right { left } else { right };
    }
    for g in &governed {
        for &k in g {
            arrow_items[k].on_a_row = true;
        }
    }
    // Rule 2: heading arrows.
    for (i, item) in items.iter().enumerate() {
        if !governed[i].is_empty() {
            continue;
        }
        if let Figure::Text(t) = &item.figure {
            if !t.char_arrows.is_empty() {
                continue;
            }
        }
        let b = item.bbox;
        let h = height(&b);
        let above: Vec<(usize, f32)> = arrow_items
            .iter()
            .enumerate()
            .filter(|(_, a)| {
                !a.on_a_row
                    && a.panel == item.panel
                    && a.bbox[3] <= b[1] + 0.3 * h
                    && a.bbox[2] >= b[0] - 1.5 * h.min(line_h)
                    && a.bbox[0] <= b[2]
            })
            .map(|(k, a)| (k, b[1] - a.bbox[3]))
            .collect();
        if let Some(&(nearest, _)) = above.iter().min_by(|x, y| x.1.total_cmp(&y.1)) {
            let row_y = centre_y(&arrow_items[nearest].bbox);
            let row_h = height(&arrow_items[nearest].bbox);
            governed[i] = above
                .iter()
                .filter(|(k, _)| (centre_y(&arrow_items[*k].bbox) - row_y).abs() < 0.5 * row_h)
                .map(|(k, _)| *k)
                .collect();
        }
    }
    governed
}
