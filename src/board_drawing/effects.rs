//! What a camera does to a board between the print and the crop a reader gets: the wall
//! around it, perspective from an off-axis viewpoint, defocus blur, glare from a ceiling
//! light, sensor noise, and something standing in front of part of it.

use image::{Rgb, RgbImage};
use imageproc::geometric_transformations::{warp, Interpolation, Projection};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// The effects on one crop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CropEffects {
    /// Wall margin around the board, as a share of the board's width.
    pub margin_share: f32,
    /// Turn of the board about its vertical axis, degrees (foreshortens one side).
    pub yaw_deg: f32,
    /// Tilt about its horizontal axis, degrees (a board seen from below).
    pub pitch_deg: f32,
    pub blur_sigma_px: f32,
    /// A bright spot: centre (shares of the crop), radius (share of the width), strength 0..1.
    pub glare: Option<([f32; 2], f32, f32)>,
    pub noise_sigma: f32,
    /// Share of the board's width hidden at its right edge by a pillar or a person.
    pub side_occlusion: f32,
    pub wall_rgb: Rgb<u8>,
}

impl CropEffects {
    /// No effect: the board on a thin wall margin.
    pub fn none() -> CropEffects {
        CropEffects {
            margin_share: 0.04,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            blur_sigma_px: 0.0,
            glare: None,
            noise_sigma: 0.0,
            side_occlusion: 0.0,
            wall_rgb: Rgb([196, 192, 184]),
        }
    }

    /// Effects as a robot's crops show them: mostly mild, sometimes harsh.
    pub fn seeded(rng: &mut ChaCha8Rng) -> CropEffects {
        let grey = rng.random_range(150..225u8);
        CropEffects {
            margin_share: rng.random_range(0.03..0.10),
            yaw_deg: rng.random_range(-28.0..28.0),
            pitch_deg: rng.random_range(-12.0..12.0),
            blur_sigma_px: if rng.random_bool(0.5) {
                rng.random_range(0.3..1.3)
            } else {
                0.0
            },
            glare: rng.random_bool(0.25).then(|| {
                (
                    [rng.random_range(0.2..0.8), rng.random_range(0.2..0.8)],
                    rng.random_range(0.08..0.22),
                    rng.random_range(0.25..0.6),
                )
            }),
            noise_sigma: rng.random_range(0.0..6.0),
            side_occlusion: if rng.random_bool(0.08) {
                rng.random_range(0.08..0.2)
            } else {
                0.0
            },
            wall_rgb: Rgb([grey, grey.saturating_sub(4), grey.saturating_sub(10)]),
        }
    }

    /// The crop: the board on the wall, warped, blurred, lit and noised.
    pub fn apply(&self, board: &RgbImage, rng: &mut ChaCha8Rng) -> RgbImage {
        let (bw, bh) = (board.width() as f32, board.height() as f32);
        let margin = (bw * self.margin_share.clamp(0.0, 0.5)).round();
        let (cw, ch) = ((bw + 2.0 * margin) as u32, (bh + 2.0 * margin) as u32);
        let mut canvas = RgbImage::from_pixel(cw, ch, self.wall_rgb);
        image::imageops::overlay(&mut canvas, board, margin as i64, margin as i64);
        if self.side_occlusion > 0.0 {
            let hidden = (bw * self.side_occlusion.clamp(0.0, 0.5)).round() as u32;
            let x0 = (margin + bw) as u32 - hidden;
            for y in 0..ch {
                for x in x0..cw {
                    canvas.put_pixel(x, y, super::OCCLUDER_RGB);
                }
            }
        }
        let mut out = self.perspective(&canvas, margin, bw, bh);
        if self.blur_sigma_px > 0.05 {
            out = imageproc::filter::gaussian_blur_f32(&out, self.blur_sigma_px);
        }
        if let Some(([gx, gy], radius, strength)) = self.glare {
            let (cx, cy, r) = (
                gx * cw as f32,
                gy * ch as f32,
                (radius * cw as f32).max(1.0),
            );
            for (x, y, p) in out.enumerate_pixels_mut() {
                let d2 = ((x as f32 - cx).powi(2) + (y as f32 - cy).powi(2)) / (r * r);
                let k = strength * (-d2).exp();
                if k > 0.01 {
                    for c in p.0.iter_mut() {
                        *c = (*c as f32 + (255.0 - *c as f32) * k).round() as u8;
                    }
                }
            }
        }
        if self.noise_sigma > 0.1 {
            if let Ok(noise) = Normal::new(0.0f32, self.noise_sigma) {
                for p in out.pixels_mut() {
                    for c in p.0.iter_mut() {
                        *c = (*c as f32 + noise.sample(rng)).clamp(0.0, 255.0) as u8;
                    }
                }
            }
        }
        out
    }

    /// Moves the board's corners as a turned and tilted board looks (one side nearer, so
    /// taller; the far side shorter and the board narrower).
    fn perspective(&self, canvas: &RgbImage, margin: f32, bw: f32, bh: f32) -> RgbImage {
        if self.yaw_deg.abs() < 0.5 && self.pitch_deg.abs() < 0.5 {
            return canvas.clone();
        }
        let yaw = self.yaw_deg.to_radians();
        let pitch = self.pitch_deg.to_radians();
        let shrink_x = bw * (1.0 - yaw.cos()) / 2.0;
        let far_y = bh * 0.35 * yaw.sin().abs();
        let shrink_y = bh * (1.0 - pitch.cos()) / 2.0;
        let far_x = bw * 0.25 * pitch.sin().abs();
        let (x0, y0, x1, y1) = (margin, margin, margin + bw, margin + bh);
        // Corners: top-left, top-right, bottom-right, bottom-left.
        let mut to = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
        to[0].0 += shrink_x;
        to[3].0 += shrink_x;
        to[1].0 -= shrink_x;
        to[2].0 -= shrink_x;
        // The side turned away is shorter.
        let (far_top, far_bottom) = if yaw > 0.0 { (1, 2) } else { (0, 3) };
        to[far_top].1 += far_y / 2.0;
        to[far_bottom].1 -= far_y / 2.0;
        to[0].1 += shrink_y;
        to[1].1 += shrink_y;
        to[2].1 -= shrink_y;
        to[3].1 -= shrink_y;
        // Seen from below, the top edge is farther, so narrower.
        let (far_a, far_b) = if pitch > 0.0 { (0, 1) } else { (3, 2) };
        to[far_a].0 += far_x / 2.0;
        to[far_b].0 -= far_x / 2.0;
        let from = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
        match Projection::from_control_points(from, to) {
            Some(p) => warp(canvas, &p, Interpolation::Bilinear, self.wall_rgb),
            None => canvas.clone(),
        }
    }
}
