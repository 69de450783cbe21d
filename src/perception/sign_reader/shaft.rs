//! Arrows by their shaft: the way a figure on a tile points, read from the one straight
//! stroke of even width that runs from its tail to its head.
//!
//! Why: mirror symmetry ([`super::arrows`]) finds an arrow's line as long as both barbs
//! survive. On a real camera's crop motion blur smears the figure one way: one barb
//! melts into the tile, the other stays, and the best mirror axis is then across the
//! arrow, or along it with the wrong end wider (a blob of the tile's rim at the tail).
//! The shaft survives blur: a run of slices across the figure, each one narrow stroke
//! with a steady centre, from one end to the wide part. The head is at the other end.
//! Only figures on tiles and discs are read this way: a letter ("T", "1", "L") has a
//! shaft too, and is told apart from an arrow by the text around it, not by its shape.

use super::arrows::{ArrowFit, Shape};

/// What the shaft test found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ShaftFit {
    /// Degrees counter-clockwise from "up" in the image, a multiple of 45: tail to head.
    pub angle_deg: f32,
    /// The shaft's length as a share of the figure's length along it.
    pub shaft_share: f32,
    /// The head's widest slice over the shaft's median width.
    pub head_over_shaft: f32,
}

/// A shaft is at least this share of the figure's length and this many slices (the
/// ends of a head's barbs are short runs of narrow slices too) ...
const MIN_SHAFT_SHARE: f32 = 0.3;
const MIN_SHAFT_SLICES: usize = 5;
/// ... its slices at most this share of the figure's wide slices ...
const NARROW_SHARE: f32 = 0.45;
/// ... and the head at least this many times the shaft's width, over at least this
/// share of the length.
const MIN_HEAD_OVER_SHAFT: f32 = 2.2;
const MIN_HEAD_SHARE: f32 = 0.2;
/// The shaft may stop this share of the length short of the tail end (the tile's rim
/// blurred onto the tail).
const TAIL_SLACK_SHARE: f32 = 0.15;

/// The most a shaft's centre may move across per slice along it (a shaft 8 degrees off
/// the axis tried moves 0.14).
const MAX_SHAFT_SLOPE: f32 = 0.2;

/// The least-squares slope of the slices' centres against their place along the axis.
fn centre_slope(slices: &[Slice]) -> f32 {
    let n = slices.len() as f32;
    if n < 2.0 {
        return 0.0;
    }
    let mean_i = (n - 1.0) / 2.0;
    let mean_c = slices.iter().map(Slice::centre).sum::<f32>() / n;
    let (mut cov, mut var) = (0.0, 0.0);
    for (i, s) in slices.iter().enumerate() {
        let di = i as f32 - mean_i;
        cov += di * (s.centre() - mean_c);
        var += di * di;
    }
    cov / var.max(1e-6)
}

/// One slice across the figure, one pixel thick along the axis.
#[derive(Clone, Copy, Default)]
struct Slice {
    count: u32,
    across_min: f32,
    across_max: f32,
    across_sum: f32,
}

impl Slice {
    fn extent(&self) -> f32 {
        if self.count == 0 {
            0.0
        } else {
            self.across_max - self.across_min + 1.0
        }
    }
    fn centre(&self) -> f32 {
        self.across_sum / self.count.max(1) as f32
    }
}

/// The way the figure points by its shaft, if it has one: the best of the four axes a
/// sign uses (each tilted up to 8 degrees either way, for perspective).
pub(crate) fn shaft_way(shape: &Shape) -> Option<ShaftFit> {
    if shape.width < 5 || shape.height < 5 {
        return None;
    }
    let (x0, y0, x1, y1) = without_rim(shape);
    let pixels: Vec<(f32, f32)> = (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| (x, y)))
        .filter(|&(x, y)| shape.mask[(y * shape.width + x) as usize])
        .map(|(x, y)| (x as f32 + 0.5, y as f32 + 0.5))
        .collect();
    if pixels.is_empty() {
        return None;
    }
    let mut best: Option<ShaftFit> = None;
    for base in [0.0f32, 45.0, 90.0, 135.0] {
        for tilt in [-8.0f32, 0.0, 8.0] {
            let Some(fit) = along_axis(&pixels, base, tilt) else {
                continue;
            };
            if best.is_none_or(|b| fit.shaft_share > b.shaft_share) {
                best = Some(fit);
            }
        }
    }
    best
}

/// The figure's box less the rows and columns at its edges that are solid across it: a
/// strip of the tile's rim that blur joined to the figure (no arrow is solid across its
/// box at an end: there is its tip or its tail).
fn without_rim(shape: &Shape) -> (u32, u32, u32, u32) {
    let on = |x: u32, y: u32| shape.mask[(y * shape.width + x) as usize];
    let (mut x0, mut y0, mut x1, mut y1) = (0, 0, shape.width, shape.height);
    let solid = |count: u32, across: u32| count as f32 >= RIM_SOLID_SHARE * across as f32;
    // Each side at most a quarter of the box, so a figure is never trimmed away.
    let (max_x, max_y) = (shape.width / 4, shape.height / 4);
    while y0 < max_y && solid((x0..x1).filter(|&x| on(x, y0)).count() as u32, x1 - x0) {
        y0 += 1;
    }
    while shape.height - y1 < max_y
        && solid((x0..x1).filter(|&x| on(x, y1 - 1)).count() as u32, x1 - x0)
    {
        y1 -= 1;
    }
    while x0 < max_x && solid((y0..y1).filter(|&y| on(x0, y)).count() as u32, y1 - y0) {
        x0 += 1;
    }
    while shape.width - x1 < max_x
        && solid((y0..y1).filter(|&y| on(x1 - 1, y)).count() as u32, y1 - y0)
    {
        x1 -= 1;
    }
    (x0, y0, x1, y1)
}

/// A row or column this solid across the figure's box is the tile's rim.
const RIM_SOLID_SHARE: f32 = 0.85;

fn along_axis(pixels: &[(f32, f32)], base_deg: f32, tilt_deg: f32) -> Option<ShaftFit> {
    let t = (base_deg + tilt_deg).to_radians();
    // "Up" in the image at 0 degrees, counter-clockwise positive (y grows downwards).
    let u = (-t.sin(), -t.cos());
    let projected: Vec<(f32, f32)> = pixels
        .iter()
        .map(|&(x, y)| (x * u.0 + y * u.1, -x * u.1 + y * u.0))
        .collect();
    let lo = projected.iter().map(|p| p.0).fold(f32::INFINITY, f32::min);
    let hi = projected
        .iter()
        .map(|p| p.0)
        .fold(f32::NEG_INFINITY, f32::max);
    let length = hi - lo;
    if !(8.0..=4096.0).contains(&length) {
        return None;
    }
    let n = length.floor() as usize + 1;
    let mut slices = vec![Slice::default(); n];
    for &(along, across) in &projected {
        let k = ((along - lo).floor() as usize).min(n - 1);
        let s = &mut slices[k];
        if s.count == 0 {
            s.across_min = across;
            s.across_max = across;
        } else {
            s.across_min = s.across_min.min(across);
            s.across_max = s.across_max.max(across);
        }
        s.count += 1;
        s.across_sum += across;
    }
    let mut extents: Vec<f32> = slices.iter().map(Slice::extent).collect();
    extents.sort_by(f32::total_cmp);
    let wide = extents[(n - 1) * 9 / 10];
    if wide < 4.0 {
        return None;
    }
    // A shaft slice is one narrow stroke: few pixels, in one run (a pictogram's legs are
    // two strokes, their extent far more than their count).
    let narrow = |s: &Slice| {
        s.count > 0 && (s.count as f32) <= NARROW_SHARE * wide && s.extent() <= s.count as f32 + 2.0
    };
    // The longest run of shaft slices of one width: a run of narrow slices is cut where
    // a slice is far from the run's median width (the tip of a triangle head narrows
    // steadily; a shaft keeps its width).
    let (mut run_start, mut run_len) = (0usize, 0usize);
    let mut k = 0;
    while k < n {
        if !narrow(&slices[k]) {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && narrow(&slices[k]) {
            k += 1;
        }
        let mut counts: Vec<u32> = slices[start..k].iter().map(|s| s.count).collect();
        counts.sort_unstable();
        let median = counts[counts.len() / 2] as f32;
        let tolerance = (0.3 * median).max(1.5);
        let mut j = start;
        while j < k {
            if (slices[j].count as f32 - median).abs() > tolerance {
                j += 1;
                continue;
            }
            let sub = j;
            while j < k && (slices[j].count as f32 - median).abs() <= tolerance {
                j += 1;
            }
            if j - sub > run_len {
                (run_start, run_len) = (sub, j - sub);
            }
        }
    }
    let shaft_share = run_len as f32 / n as f32;
    if shaft_share < MIN_SHAFT_SHARE || run_len < MIN_SHAFT_SLICES {
        return None;
    }
    // The shaft runs along the axis: its centre holds steady across the slices, where a
    // barb, a stroke of even width too, drifts across them (about a pixel a slice).
    let shaft = &slices[run_start..run_start + run_len];
    if centre_slope(shaft).abs() > MAX_SHAFT_SLOPE {
        return None;
    }
    // It starts at the tail end, give or take the slack; the head is the other side.
    let slack = ((TAIL_SLACK_SHARE * n as f32).ceil() as usize).max(1);
    let run_end = run_start + run_len;
    let (head, towards_plus) = if run_start <= slack {
        (&slices[run_end..], true)
    } else if n - run_end <= slack {
        (&slices[..run_start], false)
    } else {
        return None;
    };
    if (head.len() as f32) < MIN_HEAD_SHARE * n as f32 {
        return None;
    }
    let mut shaft_counts: Vec<u32> = shaft.iter().map(|s| s.count).collect();
    shaft_counts.sort_unstable();
    let shaft_w = shaft_counts[run_len / 2].max(1) as f32;
    let head_w = head.iter().map(Slice::extent).fold(0.0, f32::max);
    let head_over_shaft = head_w / shaft_w;
    if head_over_shaft < MIN_HEAD_OVER_SHAFT {
        return None;
    }
    let angle = if towards_plus {
        base_deg
    } else {
        base_deg + 180.0
    };
    Some(ShaftFit {
        angle_deg: if angle > 180.0 { angle - 360.0 } else { angle },
        shaft_share,
        head_over_shaft,
    })
}

/// A mirror-symmetry fit with the way its shaft says, where the figure has a plain one:
/// for a figure cut out of a disc or square, where a shape with no clean symmetry is
/// more often a pictogram than a blurred arrow.
pub(crate) fn turned_by_shaft(fit: Option<ArrowFit>, shape: &Shape) -> Option<ArrowFit> {
    let fit = fit?;
    Some(match shaft_way(shape) {
        Some(s) => ArrowFit {
            angle_deg: s.angle_deg,
            by_shaft: true,
            ..fit
        },
        None => fit,
    })
}

/// The arrow a figure cut out of (or printed on) a tile is: its shaft says which way it
/// points where it has one, mirror symmetry where it has none (a chevron). A figure
/// whose symmetry blur has spoilt is still an arrow if its shaft is plain.
pub(crate) fn figure_arrow(shape: &Shape, min_symmetry: f32) -> Option<ArrowFit> {
    let symmetric = shape
        .arrow_with(0.8, 1.15)
        .filter(|f| f.symmetry >= min_symmetry);
    let shaft = shaft_way(shape);
    match (symmetric, shaft) {
        (Some(fit), Some(s)) => Some(ArrowFit {
            angle_deg: s.angle_deg,
            by_shaft: true,
            ..fit
        }),
        (Some(fit), None) => Some(fit),
        (None, Some(s)) => Some(ArrowFit {
            angle_deg: s.angle_deg,
            symmetry: shape.arrow_with(0.0, 0.0).map_or(0.0, |f| f.symmetry),
            head_ratio: s.head_over_shaft,
            confidence: (0.5 + 0.5 * s.shaft_share).min(0.8),
            by_shaft: true,
        }),
        (None, None) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(rows: &[&str]) -> (Vec<bool>, u32, u32) {
        let h = rows.len() as u32;
        let w = rows[0].len() as u32;
        let mask = rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '#'))
            .collect();
        (mask, w, h)
    }

    /// An up arrow off a real camera's crop at the tile's own threshold: the right barb
    /// melted into the tile by motion blur, so the best mirror axis is across it.
    const BLURRED_UP: [&str; 21] = [
        "............##...",
        "..........#####..",
        "..........######.",
        ".........########",
        "........#########",
        ".......##########",
        ".....############",
        "...####...######.",
        ".#####....######.",
        "#####......#####.",
        "###........#####.",
        "...........####..",
        "...........####..",
        "...........####..",
        "...........####..",
        "...........####..",
        "...........####..",
        "...........####..",
        "...........####..",
        "...........###...",
        "............#....",
    ];

    #[test]
    fn a_blurred_up_arrow_points_up_by_its_shaft() {
        let (mask, width, height) = parse(&BLURRED_UP);
        let shape = Shape {
            width,
            height,
            mask: &mask,
        };
        let fit = shaft_way(&shape).expect("a shaft");
        assert_eq!(fit.angle_deg, 0.0, "{fit:?}");
        let arrow = figure_arrow(&shape, 0.85).expect("an arrow");
        assert_eq!(arrow.angle_deg, 0.0, "{arrow:?}");
    }

    #[test]
    fn the_same_arrow_turned_points_each_way() {
        let (mask, w, h) = parse(&BLURRED_UP);
        // Down: flipped top to bottom; left and right: transposed.
        let down: Vec<bool> = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, h - 1 - y)))
            .map(|(x, y)| mask[(y * w + x) as usize])
            .collect();
        // Transposed, new (x, y) is old (y, x): the head at the top comes to the left.
        let left: Vec<bool> = (0..w)
            .flat_map(|y| (0..h).map(move |x| (x, y)))
            .map(|(x, y)| mask[(x * w + y) as usize])
            .collect();
        let right: Vec<bool> = (0..w)
            .flat_map(|y| (0..h).map(move |x| (h - 1 - x, y)))
            .map(|(x, y)| mask[(x * w + y) as usize])
            .collect();
        for (m, mw, mh, want) in [
            (&down, w, h, 180.0),
            (&left, h, w, 90.0),
            (&right, h, w, -90.0),
        ] {
            let shape = Shape {
                width: mw,
                height: mh,
                mask: m,
            };
            let fit = shaft_way(&shape).expect("a shaft");
            assert_eq!(fit.angle_deg, want, "{fit:?}");
        }
    }

    #[test]
    fn a_chevron_a_disc_and_two_legs_have_no_shaft() {
        let chevron = parse(&[
            "##......", ".##.....", "..##....", "...##...", "....##..", "...##...", "..##....",
            ".##.....", "##......",
        ]);
        let legs = parse(&[
            "..####..", "..####..", "########", "########", "########", "########", "##....##",
            "##....##", "##....##", "##....##", "##....##", "##....##",
        ]);
        for (mask, width, height) in [chevron, legs] {
            let shape = Shape {
                width,
                height,
                mask: &mask,
            };
            assert!(shaft_way(&shape).is_none());
        }
        let disc: Vec<bool> = (0..30 * 30)
            .map(|i| {
                let (x, y) = ((i % 30) as f32 - 14.5, (i / 30) as f32 - 14.5);
                x * x + y * y < 200.0
            })
            .collect();
        let shape = Shape {
            width: 30,
            height: 30,
            mask: &disc,
        };
        assert!(shaft_way(&shape).is_none());
    }

    /// Every arrow this project draws, in every direction: where the shaft test sees a
    /// shaft, it points the way the arrow was drawn.
    #[test]
    fn drawn_arrows_point_where_they_were_drawn_by_their_shafts() {
        let mut seen = 0;
        for (arrow, d, mask, width, height) in super::super::arrows::tests::drawn_arrows() {
            let shape = Shape {
                width,
                height,
                mask: &mask,
            };
            if let Some(fit) = shaft_way(&shape) {
                seen += 1;
                assert_eq!(
                    super::super::arrows::direction_of(fit.angle_deg, false, false),
                    d,
                    "{arrow:?} {d:?}: {fit:?}"
                );
            }
        }
        assert!(seen >= 8, "shafts seen on {seen} of 32 drawn arrows");
    }

    /// A small up arrow of a generated board read from afar: its shaft is along it, not
    /// across (the head's rows, cut by the axis, are no shaft).
    #[test]
    fn a_small_up_arrow_points_up() {
        let (mask, width, height) = parse(&[
            ".....#....",
            "....##....",
            "...#####..",
            "..######..",
            "..#######.",
            ".#########",
            "##########",
            "##########",
            "...######.",
            "...#####..",
            "....####..",
            "....####..",
            "....####..",
            "....####..",
            "....####..",
            "....####..",
            "....####..",
            "....####..",
            "....####..",
            ".....##...",
        ]);
        let shape = Shape {
            width,
            height,
            mask: &mask,
        };
        let fit = shaft_way(&shape).expect("a shaft");
        assert_eq!(fit.angle_deg, 0.0, "{fit:?}");
    }
}
