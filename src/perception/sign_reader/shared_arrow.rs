//! Layout rule 6 of the offline reader (see the rules in `sign_reader`): a panel's one
//! arrow beside a stack of its lines governs the whole stack.

use super::{centre_y, height, ArrowItem, Figure, Item};

/// Rule 6: a panel's one arrow standing beside a stack of its lines governs every line of
/// the stack that has no arrow of its own (a group of places sent one way: split-panel
/// boards draw one big arrow at the middle of each panel's lines, taller lists than the
/// arrow itself). The stack is the panel's lines and pictograms one under another with
/// no gap wider than a line; a line much taller than the others (a header) is not in it.
pub(super) fn shared_arrow(items: &[Item], arrows: &[ArrowItem], governed: &mut [Vec<usize>]) {
    let panels: std::collections::BTreeSet<u32> = arrows.iter().map(|a| a.panel).collect();
    for panel in panels {
        let mine: Vec<usize> = (0..arrows.len())
            .filter(|&k| arrows[k].panel == panel)
            .collect();
        // One arrow, seen perhaps twice (its shape and its character): all overlap the first.
        let first = arrows[mine[0]].bbox;
        if !mine
            .iter()
            .all(|&k| crate::perception::trigger::iou(&arrows[k].bbox, &first) > 0.3)
        {
            continue;
        }
        let mut stack: Vec<usize> = (0..items.len())
            .filter(|&i| items[i].panel == panel)
            .filter(|&i| governed[i].iter().all(|k| mine.contains(k)))
            .filter(|&i| match &items[i].figure {
                Figure::Text(t) => t.char_arrows.is_empty() || !governed[i].is_empty(),
                Figure::Symbol(..) => true,
            })
            .collect();
        let mut heights: Vec<f32> = stack.iter().map(|&i| height(&items[i].bbox)).collect();
        heights.sort_by(f32::total_cmp);
        let Some(&median_h) = heights.get(heights.len() / 2) else {
            continue;
        };
        stack.retain(|&i| height(&items[i].bbox) <= 1.35 * median_h);
        stack.sort_by(|&a, &b| items[a].bbox[1].total_cmp(&items[b].bbox[1]));
        if stack.len() < 2
            || stack
                .windows(2)
                .any(|w| items[w[1]].bbox[1] - items[w[0]].bbox[3] > 1.2 * median_h)
        {
            continue;
        }
        let top = items[stack[0]].bbox[1];
        let bottom = stack.iter().map(|&i| items[i].bbox[3]).fold(top, f32::max);
        let left = stack
            .iter()
            .map(|&i| items[i].bbox[0])
            .fold(f32::INFINITY, f32::min);
        let right = stack.iter().map(|&i| items[i].bbox[2]).fold(0.0, f32::max);
        let beside = first[2] <= left + 0.3 * median_h || first[0] >= right - 0.3 * median_h;
        if !beside || !(top..=bottom).contains(&centre_y(&first)) {
            continue;
        }
        for &i in &stack {
            if governed[i].is_empty() {
                governed[i] = mine.clone();
            }
        }
    }
}
