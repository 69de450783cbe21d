//! Rendering what the robot's camera sees: RGB and depth frames by ray casting. Per image
//! column a horizontal ray finds the nearest wall (walls are vertical, floor-to-ceiling);
//! per pixel the floor and ceiling planes; sign boards are textured rectangles (drawn by
//! [`crate::board_drawing`]) intersected per pixel inside their projected bounds, so text and
//! arrows are real pixels for OCR and detection. Depth is along the optical axis (z), as
//! depth cameras report it. Plain shading, no lighting: enough for the perception chain.

use crate::board_drawing::{render_board, render_board_styled, BoardStyle};
use crate::camera::CameraIntrinsics;
use crate::floorplan::{FloorPlan, SignFeature};
use image::{Rgb, RgbImage};
use std::collections::HashMap;

pub const CEILING_HEIGHT_M: f64 = 3.0;
const FAR_M: f32 = 40.0;

/// A rendered frame: RGB and depth (metres, row-major, `f32::INFINITY` where nothing).
#[derive(Clone, Debug)]
pub struct RenderedFrame {
    pub rgb: RgbImage,
    pub depth_m: Vec<f32>,
}

impl RenderedFrame {
    pub fn depth_image(&self) -> crate::perception::plane::DepthImage {
        crate::perception::plane::DepthImage::Metres {
            width: self.rgb.width(),
            height: self.rgb.height(),
            data: self
                .depth_m
                .iter()
                .map(|&d| if d.is_finite() { d } else { 0.0 })
                .collect(),
        }
    }

    /// The depth as a 16-bit PNG in millimetres (as depth cameras write them).
    pub fn depth_png_mm(&self) -> image::ImageBuffer<image::Luma<u16>, Vec<u16>> {
        let (w, h) = self.rgb.dimensions();
        image::ImageBuffer::from_fn(w, h, |x, y| {
            let d = self.depth_m[(y * w + x) as usize];
            image::Luma([if d.is_finite() {
                (d * 1000.0).clamp(0.0, 65535.0) as u16
            } else {
                0
            }])
        })
    }

    /// The depth as a picture people can read (16-bit millimetres look black in most
    /// viewers): near red through yellow and green to far blue over 0 to `far_m`, no depth
    /// black.
    pub fn depth_preview(&self, far_m: f64) -> image::RgbImage {
        let (w, h) = self.rgb.dimensions();
        let far_m = far_m.max(0.1);
        image::RgbImage::from_fn(w, h, |x, y| {
            let d = self.depth_m[(y * w + x) as usize];
            if !(d.is_finite() && d > 0.0) {
                return image::Rgb([0, 0, 0]);
            }
            let t = (f64::from(d) / far_m).clamp(0.0, 1.0);
            // Four stops: red (0), yellow (1/3), green (2/3), blue (1).
            let stops = [
                [220.0, 30.0, 30.0],
                [240.0, 220.0, 40.0],
                [40.0, 180.0, 70.0],
                [40.0, 70.0, 200.0],
            ];
            let s = t * 3.0;
            let i = (s.floor() as usize).min(2);
            let f = s - i as f64;
            let mix = |k: usize| (stops[i][k] * (1.0 - f) + stops[i + 1][k] * f).round() as u8;
            image::Rgb([mix(0), mix(1), mix(2)])
        })
    }
}

/// Where the camera is: map-frame position, heading (counter-clockwise from east), height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    pub x_m: f64,
    pub y_m: f64,
    pub level: i64,
    pub heading_rad: f64,
    pub height_m: f64,
}

/// How the boards of a scene look.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum BoardLook {
    /// Each board in its own style, seeded by its id (layouts, colours, typefaces, arrow
    /// forms, as `board_drawing::styles` draws them), as a real building's signs differ.
    #[default]
    Varied,
    /// Every board white on dark blue with an arrow before each line.
    Classic,
}

/// Caches each board's texture (drawing text is the slow part).
#[derive(Default)]
pub struct SceneRenderer {
    textures: HashMap<i64, RgbImage>,
    pub board_look: BoardLook,
}

const WALL: [f32; 3] = [196.0, 190.0, 178.0];
const FLOOR: [f32; 3] = [150.0, 142.0, 128.0];
const CEILING: [f32; 3] = [232.0, 232.0, 228.0];

impl SceneRenderer {
    pub fn new() -> Self {
        SceneRenderer::default()
    }

    /// A renderer whose boards all have the classic look.
    pub fn classic() -> Self {
        SceneRenderer {
            board_look: BoardLook::Classic,
            ..SceneRenderer::default()
        }
    }

    /// Renders the view; `extra_boards` are drawn too (distractor panels in tests).
    pub fn render(
        &mut self,
        plan: &FloorPlan,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        extra_boards: &[SignFeature],
    ) -> RenderedFrame {
        let (w, h) = (k.width_px, k.height_px);
        let (ch, sh) = (camera.heading_rad.cos(), camera.heading_rad.sin());
        let forward = [ch, sh];
        let left = [-sh, ch];
        let mut rgb = RgbImage::new(w, h);
        let mut depth = vec![f32::INFINITY; (w * h) as usize];
        let walls: Vec<[[f64; 2]; 2]> = plan
            .walls
            .iter()
            .filter(|wall| wall.level == camera.level)
            .flat_map(|wall| {
                wall.points
                    .windows(2)
                    .map(|s| [s[0], s[1]])
                    .collect::<Vec<_>>()
            })
            .collect();
        for u in 0..w {
            let xc = (u as f64 + 0.5 - k.cx_px) / k.fx_px;
            // Horizontal ray with unit forward component: its parameter is optical depth.
            let d = [forward[0] - left[0] * xc, forward[1] - left[1] * xc];
            let wall_t = walls
                .iter()
                .filter_map(|s| crate::geometry::ray_segment(camera.x_m, camera.y_m, d, s[0], s[1]))
                .fold(f64::INFINITY, f64::min);
            for v in 0..h {
                let yc = (v as f64 + 0.5 - k.cy_px) / k.fy_px;
                let plane_t = if yc > 1e-9 {
                    camera.height_m / yc
                } else if yc < -1e-9 {
                    (CEILING_HEIGHT_M - camera.height_m) / -yc
                } else {
                    f64::INFINITY
                };
                let (t, colour) = if wall_t < plane_t {
                    (wall_t, WALL)
                } else if yc > 0.0 {
                    (plane_t, FLOOR)
                } else {
                    (plane_t, CEILING)
                };
                let i = (v * w + u) as usize;
                if t.is_finite() && t < FAR_M as f64 {
                    // Farther is darker, so walls and floor read as surfaces.
                    let shade = (1.0 - (t as f32 / FAR_M) * 0.6).clamp(0.3, 1.0);
                    rgb.put_pixel(u, v, Rgb(colour.map(|c| (c * shade) as u8)));
                    depth[i] = t as f32;
                } else {
                    rgb.put_pixel(u, v, Rgb([60, 60, 60]));
                }
            }
        }
        let boards: Vec<&SignFeature> = plan
            .signs
            .iter()
            .chain(extra_boards)
            .filter(|s| s.level == camera.level)
            .collect();
        for sign in boards {
            self.draw_board(sign, k, camera, &mut rgb, &mut depth);
        }
        RenderedFrame {
            rgb,
            depth_m: depth,
        }
    }

    /// Projected bounds `[x1, y1, x2, y2]` of a board in the image, if any corner is in
    /// front of the camera and the board faces it.
    pub fn board_bounds_px(
        sign: &SignFeature,
        k: &CameraIntrinsics,
        camera: &CameraPose,
    ) -> Option<[f64; 4]> {
        let corners = board_corners(sign);
        let normal = facing(sign);
        let to_camera = [camera.x_m - sign.x_m, camera.y_m - sign.y_m];
        if to_camera[0] * normal[0] + to_camera[1] * normal[1] <= 0.0 {
            return None;
        }
        let mut bounds = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut any = false;
        for c in corners {
            let (xc, yc, zc) = to_camera_frame(camera, c);
            if zc <= 0.05 {
                return None;
            }
            any = true;
            let (u, v) = (k.fx_px * xc / zc + k.cx_px, k.fy_px * yc / zc + k.cy_px);
            bounds = [
                bounds[0].min(u),
                bounds[1].min(v),
                bounds[2].max(u),
                bounds[3].max(v),
            ];
        }
        any.then_some(bounds)
    }

    fn draw_board(
        &mut self,
        sign: &SignFeature,
        k: &CameraIntrinsics,
        camera: &CameraPose,
        rgb: &mut RgbImage,
        depth: &mut [f32],
    ) {
        let Some(bounds) = Self::board_bounds_px(sign, k, camera) else {
            return;
        };
        let (w, h) = (k.width_px as f64, k.height_px as f64);
        let x0 = bounds[0].floor().max(0.0) as u32;
        let y0 = bounds[1].floor().max(0.0) as u32;
        let x1 = bounds[2].ceil().min(w - 1.0);
        let y1 = bounds[3].ceil().min(h - 1.0);
        if x1 < 0.0 || y1 < 0.0 || (x0 as f64) > x1 || (y0 as f64) > y1 {
            return;
        }
        let look = self.board_look;
        let texture = self
            .textures
            .entry(sign.id)
            // Each board in its own look (seeded by its id), as a real building's signs
            // differ; door plates too.
            .or_insert_with(|| match look {
                BoardLook::Varied => render_board_styled(sign, 512, &BoardStyle::for_sign(sign)),
                BoardLook::Classic => render_board(sign, 512),
            });
        let (tw, th) = texture.dimensions();
        let n = facing(sign);
        let right = [-n[1], n[0]];
        let (ch, sh) = (camera.heading_rad.cos(), camera.heading_rad.sin());
        let [bw, bh] = sign.size_m;
        for v in y0..=(y1 as u32) {
            let yc = (v as f64 + 0.5 - k.cy_px) / k.fy_px;
            for u in x0..=(x1 as u32) {
                let xc = (u as f64 + 0.5 - k.cx_px) / k.fx_px;
                // Ray in the map frame, unit forward component (parameter = optical depth).
                let d = [ch + sh * xc, sh - ch * xc, -yc];
                let denom = d[0] * n[0] + d[1] * n[1];
                if denom.abs() < 1e-9 {
                    continue;
                }
                let t = ((sign.x_m - camera.x_m) * n[0] + (sign.y_m - camera.y_m) * n[1]) / denom;
                if t <= 0.0 {
                    continue;
                }
                let i = (v * k.width_px + u) as usize;
                // Boards hang on walls: win ties within 5 cm.
                if t as f32 > depth[i] + 0.05 {
                    continue;
                }
                let p = [
                    camera.x_m + t * d[0],
                    camera.y_m + t * d[1],
                    camera.height_m + t * d[2],
                ];
                let along = (p[0] - sign.x_m) * right[0] + (p[1] - sign.y_m) * right[1];
                let s = along / bw + 0.5;
                let q = 0.5 - (p[2] - sign.height_m) / bh;
                if !(0.0..1.0).contains(&s) || !(0.0..1.0).contains(&q) {
                    continue;
                }
                let texel = texture.get_pixel(
                    ((s * tw as f64) as u32).min(tw - 1),
                    ((q * th as f64) as u32).min(th - 1),
                );
                rgb.put_pixel(u, v, *texel);
                depth[i] = t as f32;
            }
        }
    }
}

/// The board's face direction (unit, map frame).
fn facing(sign: &SignFeature) -> [f64; 2] {
    let f = sign.facing_deg.to_radians();
    [f.cos(), f.sin()]
}

/// Corners (map frame, metres) of a board: you face it looking along -normal, its right
/// edge is to your right.
fn board_corners(sign: &SignFeature) -> [[f64; 3]; 4] {
    let n = facing(sign);
    let right = [-n[1], n[0]];
    let [bw, bh] = sign.size_m;
    let corner = |sx: f64, sz: f64| {
        [
            sign.x_m + right[0] * sx * bw / 2.0,
            sign.y_m + right[1] * sx * bw / 2.0,
            sign.height_m + sz * bh / 2.0,
        ]
    };
    [
        corner(-1.0, 1.0),
        corner(1.0, 1.0),
        corner(1.0, -1.0),
        corner(-1.0, -1.0),
    ]
}

/// Map point to camera frame (x right, y down, z forward).
fn to_camera_frame(camera: &CameraPose, p: [f64; 3]) -> (f64, f64, f64) {
    let (dx, dy, dz) = (p[0] - camera.x_m, p[1] - camera.y_m, p[2] - camera.height_m);
    let (ch, sh) = (camera.heading_rad.cos(), camera.heading_rad.sin());
    let forward = dx * ch + dy * sh;
    let left = -dx * sh + dy * ch;
    (-left, -dz, forward)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cue::{Cue, Direction};

    fn plan_with_board(facing_deg: f64) -> FloorPlan {
        let text = format!(
            r#"{{"type": "FeatureCollection", "features": [
            {{"type": "Feature", "geometry": {{"type": "Point", "coordinates": [0, 0]}}, "properties": {{"id": 1}}}},
            {{"type": "Feature", "geometry": {{"type": "Point", "coordinates": [10, 0]}}, "properties": {{"id": 2, "name": "EXIT"}}}},
            {{"type": "Feature", "geometry": {{"type": "MultiLineString", "coordinates": [[[0, 0], [10, 0]]]}}, "properties": {{"id": 3, "startid": 1, "endid": 2}}}},
            {{"type": "Feature", "geometry": {{"type": "Point", "coordinates": [5, 0]}}, "properties": {{"id": 10, "metadata": {{"kind": "sign", "facing_deg": {facing_deg}, "size_m": [1.0, 0.5], "height_m": 1.2, "cues": [{{"place": "EXIT", "label": "text", "dir": "left"}}]}}}}}}
            ]}}"#
        );
        crate::floorplan::parse_floor_plan(&text, "t").unwrap()
    }

    #[test]
    fn a_board_head_on_projects_where_pinhole_geometry_says_with_its_depth() {
        let plan = plan_with_board(180.0);
        let k = CameraIntrinsics::default();
        let camera = CameraPose {
            x_m: 1.0,
            y_m: 0.0,
            level: 0,
            heading_rad: 0.0,
            height_m: 1.2,
        };
        let frame = SceneRenderer::new().render(&plan, &k, &camera, &[]);
        // 1 m wide at 4 m with fx = 320: 80 px wide, centred.
        let b = SceneRenderer::board_bounds_px(&plan.signs[0], &k, &camera).unwrap();
        assert!(
            (b[2] - b[0] - 80.0).abs() < 0.5 && (b[0] + b[2] - 640.0).abs() < 0.5,
            "{b:?}"
        );
        let centre = frame.depth_m[(240 * 640 + 320) as usize];
        assert!((centre - 4.0).abs() < 1e-3, "{centre}");
        assert_eq!(
            *frame.rgb.get_pixel(285, 240),
            crate::board_drawing::PANEL_RGB
        );
        // Seen from behind, a board is not drawn.
        let behind = plan_with_board(0.0);
        assert!(SceneRenderer::board_bounds_px(&behind.signs[0], &k, &camera).is_none());
        let _ = Cue::text("EXIT", Direction::Left);
    }
}
