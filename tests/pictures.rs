//! Pictures as a user sees them: PNGs carry text (the bundled font), a geo-referenced
//! campus fills its panels, belief pictures and bench plots are drawn, and a picture path
//! that cannot work is refused before the run.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn signnav(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run signnav")
}

fn luma(path: &Path) -> image::GrayImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_luma8()
}

/// Dark pixels in rows `rows` of the picture: text is dark on white, and nothing but
/// text is drawn in a title band.
fn dark_pixels(img: &image::GrayImage, rows: std::ops::Range<u32>) -> usize {
    rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| y < img.height() && img.get_pixel(x, y).0[0] < 110)
        .count()
}

#[test]
fn png_pictures_carry_their_titles_and_labels() {
    let dir = tempfile::tempdir().unwrap();
    let mission_png = dir.path().join("mission.png");
    let belief_png = dir.path().join("belief.png");
    let out = signnav(&[
        "-q",
        "mission",
        "--render",
        mission_png.to_str().unwrap(),
        "--render-belief",
        belief_png.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mission = luma(&mission_png);
    // The caption ("hospital level 0 | goal ...") sits in the top 30 rows.
    let title = dark_pixels(&mission, 0..30);
    assert!(
        title > 300,
        "mission PNG title band has {title} dark pixels: no text?"
    );
    let belief = luma(&belief_png);
    let title = dark_pixels(&belief, 0..36);
    assert!(
        title > 300,
        "belief PNG title band has {title} dark pixels: no text?"
    );

    let plot = dir.path().join("bench.png");
    let out = signnav(&[
        "-q",
        "bench",
        "--maps",
        "maps/hospital.geojson",
        "--episodes",
        "4",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let plot = luma(&plot);
    let title = dark_pixels(&plot, 0..40);
    assert!(
        title > 200,
        "bench PNG title band has {title} dark pixels: no text?"
    );
}

#[test]
fn svg_pictures_name_what_the_robot_read_and_explain_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("m.svg");
    let belief = dir.path().join("b.svg");
    let report = dir.path().join("r.json");
    let out = signnav(&[
        "-q",
        "mission",
        "--render",
        svg.to_str().unwrap(),
        "--render-belief",
        belief.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&svg).unwrap();
    for legend in ["start", "goal", "sign read", "sign not read", "path driven"] {
        assert!(text.contains(legend), "legend lacks {legend:?}");
    }
    assert!(
        text.contains(" m</text>") || text.contains(" m\n</text>"),
        "no scale bar"
    );
    let belief = std::fs::read_to_string(&belief).unwrap();
    assert!(belief.contains("the robot&apos;s own map") || belief.contains("the robot's own map"));
    assert!(belief.contains("top p"));
    assert!(belief.contains("top hypothesis"));
}

/// The NUS graph is in UTM metres with a stray "world" node at (0, 0) on a level of its
/// own: the drawing follows the route graph, so the campus fills the panel and no level
/// panel is empty.
#[test]
fn a_geo_referenced_campus_fills_its_panels() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("nus.png");
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        "fixtures/nus_navgraph.geojson",
        "--goal",
        "LT 19",
        "--max-time-s",
        "5",
        "--render",
        png.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let img = luma(&png);
    // Rows below the caption holding corridor grey or darker: the campus spans most of
    // the height, not a strip.
    let drawn_rows = (40..img.height())
        .filter(|&y| (0..img.width()).any(|x| img.get_pixel(x, y).0[0] < 200))
        .count();
    let share = drawn_rows as f64 / (img.height() - 40) as f64;
    assert!(share > 0.6, "the campus covers {share:.2} of the rows");
    // One panel per level of the route graph: the NUS graph's route is on levels 1 and up.
    let levels = signnav::floorplan::FloorPlan::load(&root().join("fixtures/nus_navgraph.geojson"))
        .unwrap()
        .route_nodes()
        .count();
    assert!(levels > 0);
    let panels = img.width() / 900;
    assert!(panels >= 1);
    for p in 0..panels {
        let column: usize = (p * 900..(p + 1) * 900)
            .flat_map(|x| (60..img.height()).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 200)
            .count();
        assert!(
            column > 2000,
            "panel {p} is (nearly) empty: {column} drawn pixels"
        );
    }
}

#[test]
fn picture_paths_that_cannot_work_are_refused_before_the_run() {
    for (args, reason) in [
        (
            vec!["mission", "--render", "x.jpg"],
            "pictures are .svg or .png",
        ),
        (
            vec!["mission", "--render-belief", "no/such/folder/b.svg"],
            "does not exist",
        ),
        (
            vec!["bench", "--plot", "x.gif"],
            "pictures are .svg or .png",
        ),
        (
            vec!["replay", "fixtures/golden/none.jsonl", "--render", "x.bmp"],
            "pictures are .svg or .png",
        ),
    ] {
        let started = std::time::Instant::now();
        let out = signnav(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(reason), "{args:?}: {stderr}");
        // Refused at once, not after a 900 s mission.
        assert!(started.elapsed().as_secs() < 30, "{args:?} ran first");
    }
}

/// The polylines of one stroke colour in an SVG written by plotters, as points.
fn polylines(svg: &str, stroke: &str) -> Vec<Vec<(f64, f64)>> {
    svg.split("<polyline")
        .skip(1)
        .filter(|p| p.contains(&format!("stroke=\"{stroke}\"")))
        .filter_map(|p| {
            let points = p.split("points=\"").nth(1)?.split('"').next()?;
            Some(
                points
                    .split_whitespace()
                    .filter_map(|xy| {
                        let (x, y) = xy.split_once(',')?;
                        Some((x.parse().ok()?, y.parse().ok()?))
                    })
                    .collect(),
            )
        })
        .collect()
}

/// Every text of an SVG written by plotters: its box (left, top, right, bottom; from the
/// font size, at a generous 0.6 em per character) and what it says.
fn texts(svg: &str) -> Vec<([f64; 4], String)> {
    svg.split("<text ")
        .skip(1)
        .filter_map(|t| {
            let attr = |name: &str| -> Option<f64> {
                t.split(&format!(" {name}=\""))
                    .nth(1)
                    .or_else(|| t.strip_prefix(&format!("{name}=\"")))?
                    .split('"')
                    .next()?
                    .parse()
                    .ok()
            };
            let (x, y, size) = (attr("x")?, attr("y")?, attr("font-size")?);
            let body = t
                .split_once('>')?
                .1
                .split("</text>")
                .next()?
                .trim()
                .to_string();
            let body = body
                .replace("&apos;", "'")
                .replace("&quot;", "\"")
                .replace("&amp;", "&");
            let w = body.chars().count() as f64 * size * 0.6;
            Some(([x, y, x + w, y + size], body))
        })
        .collect()
}

/// On a mission that rides a lift (campus, level 0 to 1): no label is printed over the
/// path driven, the ride is marked on both levels, and the legend stands beside the plan
/// (right of every corridor), not over it.
#[test]
fn labels_stand_beside_the_path_and_the_legend_beside_the_plan() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("m.svg");
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        "maps/campus.geojson",
        "--goal",
        "Robotics Lab",
        "--seed",
        "2",
        "--render",
        svg.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&svg).unwrap();
    let path = polylines(&svg, "#DC1E1E");
    let labels = texts(&svg);
    assert!(
        labels.iter().any(|(_, t)| t == "up to level 1"),
        "{labels:?}"
    );
    assert!(
        labels.iter().any(|(_, t)| t == "up from level 0"),
        "{labels:?}"
    );
    // The legend's own line sample is red too: the path is the polylines of many points.
    let driven: Vec<(f64, f64)> = path.into_iter().filter(|p| p.len() > 2).flatten().collect();
    assert!(driven.len() > 20, "{} path points", driven.len());
    let mut checked = 0;
    for (b, text) in &labels {
        if text.contains("level") && text.contains(" | ") {
            continue; // a panel's title
        }
        checked += 1;
        let under = driven.iter().find(|(x, y)| {
            *x > b[0] + 1.0 && *x < b[2] - 1.0 && *y > b[1] + 1.0 && *y < b[3] - 1.0
        });
        assert!(
            under.is_none(),
            "{text:?} at {b:?} is printed over the path at {under:?}"
        );
    }
    assert!(checked > 10, "{checked} labels");
    let corridors_right = polylines(&svg, "#BEBEBE")
        .into_iter()
        .flatten()
        .map(|p| p.0)
        .fold(f64::MIN, f64::max);
    let legend = labels
        .iter()
        .find(|(_, t)| t == "path driven")
        .expect("a legend");
    assert!(
        legend.0[0] > corridors_right,
        "legend at {:?}, corridors to {corridors_right}",
        legend.0
    );
}

/// A goal whose name two levels share ("Toilets" on levels 0 and 1): the picture rings
/// and names the one the robot reached (level 1, the right panel), not the first of the
/// name (level 0).
#[test]
fn the_goal_drawn_is_the_one_reached() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("two.geojson");
    let svg = dir.path().join("m.svg");
    let report = dir.path().join("r.json");
    let made = signnav(&[
        "-q",
        "map",
        "generate",
        "--seed",
        "5",
        "--levels",
        "2",
        "--junctions",
        "40",
        "--out",
        plan.to_str().unwrap(),
    ]);
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        plan.to_str().unwrap(),
        "--goal",
        "Toilets",
        "--start",
        "41",
        "--seed",
        "1",
        "--render",
        svg.to_str().unwrap(),
        "--report",
        report.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    let last = r["trajectory"].as_array().unwrap().last().unwrap().clone();
    assert_eq!(
        last[2].as_f64(),
        Some(1.0),
        "the premise: it arrives on level 1"
    );
    let svg = std::fs::read_to_string(&svg).unwrap();
    let goal_labels: Vec<[f64; 4]> = svg
        .split("<text ")
        .skip(1)
        .filter(|t| {
            let (tag, rest) = t.split_once('>').unwrap_or((t, ""));
            let body = rest.split("</text>").next().unwrap_or("");
            tag.contains("fill=\"#C800A0\"") && body.trim() == "Toilets"
        })
        .filter_map(|t| t.split("x=\"").nth(1)?.split('"').next()?.parse().ok())
        .map(|x: f64| [x, 0.0, 0.0, 0.0])
        .collect();
    assert_eq!(goal_labels.len(), 1, "one goal label");
    // Panels are 900 px wide, level 0 first.
    assert!(
        goal_labels[0][0] > 900.0,
        "the goal label is on level 0: {goal_labels:?}"
    );
}

/// A mapless run's picture shows each board it read and the arrow it followed there:
/// thick black arrows from the viewpoints, and a label that says what it followed, one
/// of the cues read there.
#[test]
fn a_mapless_picture_shows_the_arrow_each_board_was_followed_by() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("m.svg");
    let out = signnav(&[
        "-q",
        "mission",
        "--map",
        "maps/hospital.geojson",
        "--goal",
        "Tower B",
        "--strategy",
        "mapless",
        "--seed",
        "3",
        "--render",
        svg.to_str().unwrap(),
    ]);
    // Failure (exit 1) is a picture too; only a refusal or a crash is not.
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(&svg).unwrap();
    let followed_arrows = svg
        .split("<polyline")
        .filter(|p| p.contains("stroke=\"#000000\" stroke-width=\"3\""))
        .count();
    let labels = texts(&svg);
    let followed: Vec<&String> = labels
        .iter()
        .map(|(_, t)| t)
        .filter(|t| t.starts_with("followed "))
        .collect();
    assert!(followed_arrows >= 2, "{followed_arrows} followed arrows");
    assert!(!followed.is_empty(), "{labels:?}");
    for label in &followed {
        // "followed TOWER B right; TOWER B right; EXIT straight-right": the cue followed
        // is one of those read.
        let (first, rest) = label
            .trim_start_matches("followed ")
            .split_once("; ")
            .unwrap_or_else(|| panic!("{label}"));
        assert!(
            rest.split("; ").any(|c| c == first) || rest.contains("; +"),
            "{label}"
        );
    }
    assert!(
        labels.iter().any(|(_, t)| t == "the arrow it followed"),
        "the legend explains the arrow"
    );
}
