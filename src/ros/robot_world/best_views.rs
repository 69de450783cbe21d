//! The best whole view of each tracked board on the way to it, kept so that a board the
//! viewpoint does not show (a viewpoint placed from a plane fitted far off the board's
//! normal looks past it) can still be read. Bounded in boards and age.

use crate::perception::plane::cut_by_frame;
use std::time::{Duration, Instant};

/// Boards whose best view is kept (the most recently improved ones): a few crops of at
/// most a frame each, so the memory stays bounded on a long mission.
pub(super) const MAX_BEST_VIEWS: usize = 24;
/// A best view narrower than this is no better than the viewpoint's failure.
const MIN_BEST_VIEW_PX: f32 = 120.0;
/// A best view older than this may no longer show the board as it is to be read (the
/// tracker may have merged or renamed it since): not used.
const BEST_VIEW_MAX_AGE: Duration = Duration::from_secs(90);

/// The best whole view of a board on the way to it: the crop, how good it is (its
/// width in pixels foreshortened by the view angle) and when it was taken.
struct BestView {
    crop: image::RgbImage,
    score: f64,
    at: Instant,
}

/// Per board, its best whole view so far, for the most recently improved
/// [`MAX_BEST_VIEWS`] boards.
#[derive(Default)]
pub(super) struct BestViews {
    views: std::collections::BTreeMap<i64, BestView>,
}

impl BestViews {
    /// Keeps the crop of board `id` in `rgb` if it is whole, wide enough and better than
    /// the one kept (wider once foreshortened by the view angle).
    pub(super) fn offer(
        &mut self,
        id: i64,
        rgb: &image::RgbImage,
        bbox: [f32; 4],
        view_deg: f64,
        now: Instant,
    ) {
        let (w, h) = rgb.dimensions();
        let width_px = bbox[2] - bbox[0];
        if cut_by_frame(bbox, w, h) != (false, false) || width_px < MIN_BEST_VIEW_PX {
            return;
        }
        let score = f64::from(width_px) * view_deg.to_radians().cos().max(0.0);
        if self.views.get(&id).is_some_and(|v| v.score >= score) {
            return;
        }
        let [x1, y1, x2, y2] = bbox.map(|v| v.max(0.0) as u32);
        let (x2, y2) = (x2.min(w), y2.min(h));
        if x2 <= x1 + 4 || y2 <= y1 + 4 {
            return;
        }
        let crop = image::imageops::crop_imm(rgb, x1, y1, x2 - x1, y2 - y1).to_image();
        self.views.insert(
            id,
            BestView {
                crop,
                score,
                at: now,
            },
        );
        while self.views.len() > MAX_BEST_VIEWS {
            let Some(oldest) = self
                .views
                .iter()
                .min_by_key(|(_, v)| v.at)
                .map(|(id, _)| *id)
            else {
                break;
            };
            self.views.remove(&oldest);
        }
    }

    /// Board `id`'s best view and its age, unless it is older than [`BEST_VIEW_MAX_AGE`].
    pub(super) fn get(&self, id: i64, now: Instant) -> Option<(&image::RgbImage, Duration)> {
        let view = self.views.get(&id)?;
        let age = now.saturating_duration_since(view.at);
        (age <= BEST_VIEW_MAX_AGE).then_some((&view.crop, age))
    }

    #[cfg(test)]
    fn len(&self) -> usize {
        self.views.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_views_keep_the_widest_whole_head_on_view_and_stay_bounded() {
        let frame = image::RgbImage::new(640, 480);
        let t0 = Instant::now();
        let mut views = BestViews::default();
        // Too narrow, then cut by the frame's edge: not kept.
        views.offer(1, &frame, [100.0, 100.0, 180.0, 150.0], 0.0, t0);
        views.offer(1, &frame, [0.0, 100.0, 300.0, 200.0], 0.0, t0);
        assert!(views.get(1, t0).is_none());
        // A whole view, then a wider but very oblique one (worse), then a wider head-on.
        views.offer(1, &frame, [100.0, 100.0, 300.0, 200.0], 10.0, t0);
        assert_eq!(views.get(1, t0).map(|(c, _)| c.width()), Some(200));
        views.offer(1, &frame, [50.0, 100.0, 400.0, 200.0], 70.0, t0);
        assert_eq!(views.get(1, t0).map(|(c, _)| c.width()), Some(200));
        views.offer(1, &frame, [50.0, 100.0, 400.0, 200.0], 5.0, t0);
        assert_eq!(views.get(1, t0).map(|(c, _)| c.width()), Some(350));
        // Too old to trust.
        assert!(views
            .get(1, t0 + BEST_VIEW_MAX_AGE + Duration::from_secs(1))
            .is_none());
        // Bounded: the oldest boards make room for newer ones.
        for id in 2..(2 + MAX_BEST_VIEWS as i64 + 5) {
            let at = t0 + Duration::from_millis(id as u64);
            views.offer(id, &frame, [100.0, 100.0, 300.0, 200.0], 0.0, at);
        }
        assert_eq!(views.len(), MAX_BEST_VIEWS);
        assert!(views.get(1, t0).is_none(), "the oldest view was dropped");
    }
}
