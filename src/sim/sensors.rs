//! The simulated robot's sensor models: odometry drift, corridor openings as a scan-based
//! detector sees them, door plates as OCR reads them, and the board tracker's id switches.
//! Every draw comes from the world's one seeded RNG, in a fixed order.

use super::{gaussian, SimConfig};
use crate::geometry::bearing_difference_deg;
use crate::sim::on_plan::ShownOpening;
use crate::world::Opening;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryNoise {
    /// Random error of each step, as a fraction of its length (1 sigma).
    pub distance_fraction: f64,
    /// Random heading error per metre driven, degrees (1 sigma; a random walk).
    pub heading_deg_per_m: f64,
    /// A wheel-radius error fixed for the run: the odometer's scale is off by a fraction
    /// drawn once with this sigma.
    pub scale_bias: f64,
}

impl OdometryNoise {
    /// Wheel odometry with a gyro, as on a typical indoor base: about 2-3 % of distance
    /// and a heading random walk of about 0.5 deg per metre.
    pub const DEFAULT: OdometryNoise = OdometryNoise {
        distance_fraction: 0.03,
        heading_deg_per_m: 1.5,
        scale_bias: 0.02,
    };
}

/// Error rates of the simulated robot's sensors other than odometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorNoise {
    /// Opening bearings, degrees (1 sigma).
    pub opening_bearing_deg: f64,
    /// Share of corridors not seen at a junction (a closed door, a corridor in shadow).
    pub opening_miss: f64,
    /// Chance that a junction shows a corridor that is not there (a recess, a glass
    /// wall); taking it ends blocked.
    pub opening_spurious: f64,
    /// Chance that the robot drives through a junction without noticing it, where a
    /// corridor goes straight on and the core expects no junction there (the laser
    /// corridor follower found 70-78 % of junctions unhinted).
    pub junction_miss: f64,
    /// Chance that a legible door plate is not read on one look.
    pub plate_miss: f64,
    /// Chance that a plate read is misread (one character wrong).
    pub plate_misread: f64,
    /// Chance that a board re-acquired after leaving the view gets a new tracker id.
    pub track_switch: f64,
    /// Chance that the sign trigger misses a board in view on one frame, where its lines
    /// are large in the image; small lines are missed more ([`trigger_miss_chance`]).
    pub trigger_miss: f64,
    /// A board's measured size (depth plane fit) is off by this fraction (1 sigma).
    pub board_size_fraction: f64,
    /// The measured view angle and distance of a board are off by this many degrees and
    /// this fraction (1 sigma).
    pub view_angle_deg: f64,
    pub distance_fraction: f64,
}

impl SensorNoise {
    /// Every sensor perfect: the idealised run, for comparison.
    pub const IDEAL: SensorNoise = SensorNoise {
        opening_bearing_deg: 0.0,
        opening_miss: 0.0,
        opening_spurious: 0.0,
        junction_miss: 0.0,
        plate_miss: 0.0,
        plate_misread: 0.0,
        track_switch: 0.0,
        trigger_miss: 0.0,
        board_size_fraction: 0.0,
        view_angle_deg: 0.0,
        distance_fraction: 0.0,
    };
    /// The default: a laser-scan corridor detector and an OCR plate reader of the kind
    /// `ros mission` runs, with the miss rates seen on them.
    pub const DEFAULT: SensorNoise = SensorNoise {
        opening_bearing_deg: 4.0,
        opening_miss: 0.03,
        opening_spurious: 0.03,
        junction_miss: 0.25,
        plate_miss: 0.3,
        plate_misread: 0.05,
        track_switch: 0.05,
        trigger_miss: 0.1,
        board_size_fraction: 0.05,
        view_angle_deg: 3.0,
        distance_fraction: 0.03,
    };
}

/// Lines of a board shorter than this in the image (pixels) are never triggered on; from
/// it up to [`SURE_LINE_PX`] the trigger's miss chance falls to its base rate.
const MIN_LINE_PX: f64 = 5.0;
const SURE_LINE_PX: f64 = 12.0;

/// The chance that the trigger misses a board on one frame: its base rate where a line of
/// the board is at least [`SURE_LINE_PX`] high in the image, rising to certain at
/// [`MIN_LINE_PX`] (a far or oblique board's text is too thin for the detector).
pub fn trigger_miss_chance(noise: &SensorNoise, line_px: f64) -> f64 {
    if noise.trigger_miss <= 0.0 {
        return 0.0;
    }
    let t = ((line_px - MIN_LINE_PX) / (SURE_LINE_PX - MIN_LINE_PX)).clamp(0.0, 1.0);
    1.0 - t * (1.0 - noise.trigger_miss)
}

/// Which sensor models a simulated run uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Sensors {
    /// Drifting odometry, noisy openings, missed and misread plates, tracker id switches.
    #[default]
    Noisy,
    /// As `noisy`, but the openings are read from a laser scan ray-cast in the floor
    /// plan's corridors (what `ros mission` does with `/scan`): misses and false ways
    /// come from the geometry, not from rates.
    Laser,
    /// Exact odometry and perfect openings, plates and tracking (today's idealised run).
    Ideal,
}

impl Sensors {
    pub fn name(self) -> &'static str {
        match self {
            Sensors::Noisy => "noisy",
            Sensors::Laser => "laser",
            Sensors::Ideal => "ideal",
        }
    }

    /// Sets the odometry and sensor models of `config` to this choice.
    pub fn apply(self, config: &mut SimConfig) {
        match self {
            Sensors::Noisy | Sensors::Laser => {
                config.odometry_noise = Some(OdometryNoise::DEFAULT);
                config.sensors = SensorNoise::DEFAULT;
            }
            Sensors::Ideal => {
                config.odometry_noise = None;
                config.sensors = SensorNoise::IDEAL;
            }
        }
        config.openings_from = match self {
            Sensors::Laser => OpeningSource::LaserScan,
            Sensors::Noisy | Sensors::Ideal => OpeningSource::Model,
        };
    }
}

/// Where a simulated robot's openings at a junction come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OpeningSource {
    /// The plan's edges through [`SensorNoise`]'s miss, spurious and bearing rates.
    #[default]
    Model,
    /// A laser scan of the plan's corridors, read by `perception::scan`.
    LaserScan,
}

/// The simulated laser: rays over the full circle, and its range (a typical 2D lidar).
pub const LASER_RAYS: usize = 720;
pub const LASER_RANGE_M: f64 = 12.0;
/// Range noise (1 sigma) and the share of rays that return nothing valid.
const LASER_RANGE_NOISE_M: f64 = 0.02;
const LASER_DROPOUT: f64 = 0.01;

/// The simulated laser's scan from a true pose: the plan's corridors ray-cast
/// ([`LASER_RAYS`] rays, [`LASER_RANGE_M`]), with range noise and dropouts drawn from `rng`.
pub fn laser_scan(
    corridors: &super::corridors::CorridorSpace,
    pose: &crate::geometry::Pose2,
    rng: &mut ChaCha8Rng,
) -> Vec<f32> {
    let mut ranges = corridors.ray_cast(
        pose.level,
        pose.x_m,
        pose.y_m,
        pose.heading_rad,
        LASER_RAYS,
        LASER_RANGE_M,
    );
    add_laser_noise(&mut ranges, rng);
    ranges
}

/// Range noise and dropouts (NaN, as drivers report them) on a clean ray-cast scan.
fn add_laser_noise(ranges: &mut [f32], rng: &mut ChaCha8Rng) {
    for r in ranges.iter_mut() {
        if rng.random::<f64>() < LASER_DROPOUT {
            *r = f32::NAN;
        } else if r.is_finite() && *r > 0.0 {
            *r = (f64::from(*r) + gaussian(rng) * LASER_RANGE_NOISE_M).max(0.0) as f32;
        }
    }
}

/// The openings a laser scan (rays as [`ray_cast_scan`](crate::perception::scan::ray_cast_scan)
/// lays them out, from the robot's heading) shows at a junction, bearings in the odometry
/// frame (`odometry_heading_deg` is the robot's heading there), each paired with the
/// plan's edge it leads along (see [`pair_scan_ways`](crate::sim::on_plan::pair_scan_ways)).
pub fn openings_from_scan(
    truth: &[(usize, Opening)],
    ranges: &[f32],
    odometry_heading_deg: f64,
) -> Vec<ShownOpening> {
    let scan = crate::perception::scan::Scan::all_round(ranges, LASER_RANGE_M);
    let read = crate::perception::scan::read_scan(&scan, &Default::default());
    crate::sim::on_plan::pair_scan_ways(truth, &read, odometry_heading_deg)
}

/// The openings the robot's sensors show at a junction, from the true ones (each with its
/// edge, in bearing order): some missed, bearings and widths noisy, now and then one that
/// is no way through.
pub fn seen_openings(
    truth: &[(usize, Opening)],
    noise: &SensorNoise,
    rng: &mut ChaCha8Rng,
) -> Vec<ShownOpening> {
    let mut seen: Vec<(Option<usize>, Opening)> = Vec::new();
    for (edge, mut o) in truth.iter().cloned() {
        if noise.opening_miss > 0.0 && rng.random::<f64>() < noise.opening_miss {
            continue;
        }
        if let Some(b) = o.bearing_deg.as_mut() {
            *b = crate::geometry::wrap_deg(*b + gaussian(rng) * noise.opening_bearing_deg);
        }
        o.width_m = (o.width_m + gaussian(rng) * 0.2 * noise.opening_bearing_deg / 4.0).max(0.5);
        seen.push((Some(edge), o));
    }
    if seen.is_empty() {
        // A robot always sees the way it can move; keep the first true opening.
        if let Some((edge, o)) = truth.first().cloned() {
            seen.push((Some(edge), o));
        }
    }
    if noise.opening_spurious > 0.0 && rng.random::<f64>() < noise.opening_spurious {
        let bearing = crate::geometry::wrap_deg(rng.random_range(-180.0..180.0));
        let clear = seen.iter().all(|(_, o)| {
            o.bearing_deg
                .is_none_or(|b| bearing_difference_deg(b, bearing) > 40.0)
        });
        if clear {
            seen.push((
                None,
                Opening {
                    handle: 0,
                    bearing_deg: Some(bearing),
                    width_m: 1.0,
                    level_change: 0,
                },
            ));
        }
    }
    seen
}

/// Door plates as read: each legible plate may be missed or misread on this look.
pub fn read_plates(legible: Vec<String>, noise: &SensorNoise, rng: &mut ChaCha8Rng) -> Vec<String> {
    let mut out = Vec::new();
    for name in legible {
        if noise.plate_miss > 0.0 && rng.random::<f64>() < noise.plate_miss {
            continue;
        }
        if noise.plate_misread > 0.0 && rng.random::<f64>() < noise.plate_misread {
            out.push(misread(&name, rng));
        } else {
            out.push(name);
        }
    }
    out
}

/// `name` with one character misread the way OCR misreads plates: a letter swapped for
/// a look-alike, or dropped.
fn misread(name: &str, rng: &mut ChaCha8Rng) -> String {
    const LOOK_ALIKE: [(char, char); 10] = [
        ('O', '0'),
        ('I', '1'),
        ('S', '5'),
        ('B', '8'),
        ('E', 'F'),
        ('a', 'o'),
        ('e', 'c'),
        ('l', 'I'),
        ('n', 'h'),
        ('r', 'n'),
    ];
    let chars: Vec<char> = name.chars().collect();
    if chars.is_empty() {
        return String::new();
    }
    let i = rng.random_range(0..chars.len());
    let mut out: Vec<char> = chars.clone();
    match LOOK_ALIKE
        .iter()
        .find(|(a, b)| *a == chars[i] || *b == chars[i])
    {
        Some(&(a, b)) => out[i] = if chars[i] == a { b } else { a },
        None => {
            out.remove(i);
        }
    }
    out.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn truth() -> Vec<(usize, Opening)> {
        [0.0, 90.0, 180.0]
            .iter()
            .enumerate()
            .map(|(i, &b)| {
                (
                    i,
                    Opening {
                        handle: 0,
                        bearing_deg: Some(b),
                        width_m: 2.0,
                        level_change: 0,
                    },
                )
            })
            .collect()
    }

    #[test]
    fn ideal_sensors_show_the_truth_and_read_every_plate() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let seen = seen_openings(&truth(), &SensorNoise::IDEAL, &mut rng);
        let expected: Vec<ShownOpening> = truth().into_iter().map(|(e, o)| (Some(e), o)).collect();
        assert_eq!(seen, expected);
        let plates = read_plates(vec!["Tower B".into()], &SensorNoise::IDEAL, &mut rng);
        assert_eq!(plates, vec!["Tower B".to_string()]);
    }

    #[test]
    fn noisy_sensors_miss_invent_and_misread_at_about_their_rates() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let noise = SensorNoise::DEFAULT;
        let (mut shown, mut spurious, mut plates, mut exact) = (0, 0, 0, 0);
        let trials = 4000;
        for _ in 0..trials {
            let seen = seen_openings(&truth(), &noise, &mut rng);
            shown += seen.iter().filter(|(e, _)| e.is_some()).count();
            spurious += seen.iter().filter(|(e, _)| e.is_none()).count();
            for (e, o) in &seen {
                if let (Some(e), Some(b)) = (e, o.bearing_deg) {
                    let d = bearing_difference_deg(b, [0.0, 90.0, 180.0][*e]);
                    assert!(d < 30.0, "bearing noise of {d} deg");
                }
            }
            for p in read_plates(vec!["Tower B".into()], &noise, &mut rng) {
                plates += 1;
                exact += usize::from(p == "Tower B");
            }
        }
        let miss = 1.0 - shown as f64 / (3 * trials) as f64;
        assert!((0.015..0.05).contains(&miss), "opening miss rate {miss}");
        let invented = spurious as f64 / trials as f64;
        assert!(
            invented > 0.005 && invented < 0.05,
            "spurious rate {invented}"
        );
        let read = plates as f64 / trials as f64;
        assert!((0.65..0.75).contains(&read), "plate read rate {read}");
        let misread = 1.0 - exact as f64 / plates as f64;
        assert!(
            (0.03..0.08).contains(&misread),
            "plate misread rate {misread}"
        );
    }

    #[test]
    fn a_misread_changes_one_character() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let m = misread("Exit 11", &mut rng);
            assert_ne!(m, "Exit 11");
            let diff = strsim::levenshtein(&m, "Exit 11");
            assert_eq!(diff, 1, "{m}");
        }
        assert_eq!(misread("", &mut rng), "");
    }
}
