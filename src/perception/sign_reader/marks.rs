//! Marks on a sign: the crop split into light and dark at Otsu's threshold, and the
//! connected regions of each, with their sizes and moments. Large regions are panels (a
//! sign's background, a header band, the wall); small ones are marks printed on them
//! (letters, arrows, pictogram tiles, dividers), whatever the colours, since both
//! polarities are labelled.

use image::{GrayImage, Luma, RgbImage};
use imageproc::region_labelling::{connected_components, Connectivity};

/// One connected region of one polarity.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Mark {
    pub id: u32,
    /// Lighter than the threshold.
    pub light: bool,
    pub area_px: u32,
    /// `[x0, y0, x1, y1]`, x1 and y1 exclusive.
    pub bbox: [u32; 4],
    pub centroid: [f32; 2],
    /// A panel: a region too large to be a printed mark.
    pub panel: bool,
}

impl Mark {
    pub(crate) fn width(&self) -> u32 {
        self.bbox[2] - self.bbox[0]
    }
    pub(crate) fn height(&self) -> u32 {
        self.bbox[3] - self.bbox[1]
    }
    pub(crate) fn bbox_f32(&self) -> [f32; 4] {
        self.bbox.map(|v| v as f32)
    }
    /// Whether `other`'s box lies inside this one's.
    pub(crate) fn contains_box(&self, other: &Mark) -> bool {
        other.bbox[0] >= self.bbox[0]
            && other.bbox[1] >= self.bbox[1]
            && other.bbox[2] <= self.bbox[2]
            && other.bbox[3] <= self.bbox[3]
    }
}

/// Every region of a crop.
pub(crate) struct MarkMap {
    pub width: u32,
    pub height: u32,
    /// Region id per pixel (row-major); ids index `marks` after subtracting 1.
    pub ids: Vec<u32>,
    pub marks: Vec<Mark>,
}

impl MarkMap {
    pub(crate) fn of(image: &RgbImage) -> MarkMap {
        let (w, h) = image.dimensions();
        // A crop a pixel thin shows no sign (and imageproc's labelling panics on a 1x1
        // image): no regions.
        if w < 2 || h < 2 {
            return MarkMap {
                width: w,
                height: h,
                ids: vec![0; (w * h) as usize],
                marks: Vec::new(),
            };
        }
        let gray: GrayImage = image::imageops::grayscale(image);
        let level = imageproc::contrast::otsu_level(&gray);
        let (w, h) = gray.dimensions();
        let light = GrayImage::from_fn(w, h, |x, y| {
            Luma([if gray.get_pixel(x, y).0[0] > level {
                255
            } else {
                0
            }])
        });
        let dark = GrayImage::from_fn(w, h, |x, y| Luma([255 - light.get_pixel(x, y).0[0]]));
        let light_ids = connected_components(&light, Connectivity::Eight, Luma([0u8]));
        let dark_ids = connected_components(&dark, Connectivity::Eight, Luma([0u8]));
        let n_light = light_ids.pixels().map(|p| p.0[0]).max().unwrap_or(0);
        let mut ids = Vec::with_capacity((w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let l = light_ids.get_pixel(x, y).0[0];
                ids.push(if l > 0 {
                    l
                } else {
                    n_light + dark_ids.get_pixel(x, y).0[0]
                });
            }
        }
        let n = ids.iter().copied().max().unwrap_or(0) as usize;
        let mut area = vec![0u32; n];
        let mut bbox = vec![[u32::MAX, u32::MAX, 0, 0]; n];
        let mut sum = vec![[0f64; 2]; n];
        for y in 0..h {
            for x in 0..w {
                let id = ids[(y * w + x) as usize];
                if id == 0 {
                    continue;
                }
                let i = id as usize - 1;
                area[i] += 1;
                let b = &mut bbox[i];
                b[0] = b[0].min(x);
                b[1] = b[1].min(y);
                b[2] = b[2].max(x + 1);
                b[3] = b[3].max(y + 1);
                sum[i][0] += x as f64;
                sum[i][1] += y as f64;
            }
        }
        let image_area = (w * h).max(1) as f32;
        // Labels are 1..=n with no gaps in each polarity, so mark i has id i + 1.
        let marks = (0..n)
            .map(|i| {
                let b = bbox[i];
                let (bw, bh) = (
                    b[2].saturating_sub(b[0]) as f32,
                    b[3].saturating_sub(b[1]) as f32,
                );
                let a = area[i].max(1) as f64;
                Mark {
                    id: i as u32 + 1,
                    light: (i as u32) < n_light,
                    area_px: area[i],
                    bbox: if area[i] == 0 { [0, 0, 0, 0] } else { b },
                    centroid: [(sum[i][0] / a) as f32, (sum[i][1] / a) as f32],
                    // Panels: large, and wide or at the crop's edge (a board, a header
                    // band, the wall); a large tile inside a board is a mark.
                    panel: (area[i] as f32 > 0.06 * image_area
                        && (bw > 0.5 * w as f32
                            || b[0] == 0
                            || b[1] == 0
                            || b[2] == w
                            || b[3] == h))
                        || (bw > 0.7 * w as f32 && bh > 0.5 * h as f32),
                }
            })
            .collect();
        MarkMap {
            width: w,
            height: h,
            ids,
            marks,
        }
    }

    pub(crate) fn mark(&self, id: u32) -> Option<&Mark> {
        id.checked_sub(1).and_then(|i| self.marks.get(i as usize))
    }

    /// The mark's pixels as a mask over its box (row-major, box width wide).
    pub(crate) fn mask(&self, mark: &Mark) -> Vec<bool> {
        let [x0, y0, x1, y1] = mark.bbox;
        let mut out = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
        for y in y0..y1 {
            for x in x0..x1 {
                out.push(self.ids[(y * self.width + x) as usize] == mark.id);
            }
        }
        out
    }

    /// Marks of the other polarity that lie inside `mark` and touch nothing outside it
    /// (the holes: an arrow cut out of a disc, a figure on a tile).
    pub(crate) fn holes(&self, mark: &Mark) -> Vec<&Mark> {
        let [x0, y0, x1, y1] = mark.bbox;
        let mut seen = std::collections::BTreeSet::new();
        for y in y0..y1 {
            for x in x0..x1 {
                let id = self.ids[(y * self.width + x) as usize];
                if id != mark.id {
                    seen.insert(id);
                }
            }
        }
        seen.into_iter()
            .filter_map(|id| self.mark(id))
            .filter(|m| m.area_px > 0 && m.light != mark.light && !m.panel && mark.contains_box(m))
            .filter(|m| {
                // Strictly inside: its box does not reach the mark's box edges, so it is
                // enclosed rather than a corner of the background.
                m.bbox[0] > x0 && m.bbox[1] > y0 && m.bbox[2] < x1 && m.bbox[3] < y1
            })
            .collect()
    }
}
