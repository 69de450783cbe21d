//! `signnav signs generate`: a seeded set of varied sign crops with their ground truth in
//! the paper's annotation format, to score a sign reader with `signnav eval recognition`.

use crate::cli::stdout::out;

use super::{BadInput, Outcome};
use anyhow::Context;
use clap::{Args, Subcommand};
use signnav::sim::sign_set::{generate_sign, ground_truth_json, style_record, MAX_SIGNS};
use std::io::Write;
use std::path::PathBuf;

#[derive(Subcommand, Debug)]
pub enum SignsCommand {
    /// Write N generated sign crops (`DIR/crops/*.png`), their ground truth
    /// (`DIR/gt_annotation.json`) and how each was drawn (`DIR/styles.jsonl`).
    Generate(GenerateArgs),
    /// Per-style breakdown of a reader's predictions on a generated set: signs fully right
    /// by layout, arrow form, typeface, colours and camera effects, and the direction
    /// accuracy on places read right.
    Report(ReportArgs),
}

#[derive(Args, Debug)]
pub struct GenerateArgs {
    /// How many signs.
    #[arg(long, default_value_t = 500)]
    pub count: u64,
    /// The set's seed: sign i of seed s is the same everywhere.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Also draw the first 12 crops as one picture (PNG), to see what the set looks like.
    #[arg(long)]
    pub sheet: Option<PathBuf>,
}

/// Crops side by side, 4 to a row, each scaled to 300 px wide.
fn contact_sheet(crops: &[image::RgbImage]) -> image::RgbImage {
    const CELL_W: u32 = 300;
    const GAP: u32 = 8;
    let scaled: Vec<image::RgbImage> = crops
        .iter()
        .map(|c| {
            let h = (c.height() as f64 * CELL_W as f64 / c.width().max(1) as f64)
                .round()
                .max(1.0) as u32;
            image::imageops::resize(c, CELL_W, h, image::imageops::FilterType::Triangle)
        })
        .collect();
    let rows: Vec<&[image::RgbImage]> = scaled.chunks(4).collect();
    let row_h: Vec<u32> = rows
        .iter()
        .map(|r| r.iter().map(|c| c.height()).max().unwrap_or(0))
        .collect();
    let width = 4 * CELL_W + 5 * GAP;
    let height = row_h.iter().sum::<u32>() + (rows.len() as u32 + 1) * GAP;
    let mut sheet = image::RgbImage::from_pixel(width, height.max(1), image::Rgb([255, 255, 255]));
    let mut y = GAP;
    for (row, h) in rows.iter().zip(&row_h) {
        for (i, crop) in row.iter().enumerate() {
            let x = GAP + i as u32 * (CELL_W + GAP);
            image::imageops::overlay(&mut sheet, crop, x as i64, y as i64);
        }
        y += h + GAP;
    }
    sheet
}

pub fn run(cmd: SignsCommand, quiet: bool) -> anyhow::Result<Outcome> {
    match cmd {
        SignsCommand::Generate(args) => generate(args, quiet),
        SignsCommand::Report(args) => report(args),
    }
}

fn generate(args: GenerateArgs, quiet: bool) -> anyhow::Result<Outcome> {
    if args.count == 0 || args.count > MAX_SIGNS {
        return Err(BadInput(format!("--count must be 1 to {MAX_SIGNS}")).into());
    }
    super::run_files::RunFiles::new()
        .output_folder("--out", Some(&args.out))
        .output("--sheet", args.sheet.as_deref())
        .check()?;
    let crops = args.out.join("crops");
    std::fs::create_dir_all(&crops).with_context(|| format!("creating {}", crops.display()))?;
    let styles_path = args.out.join("styles.jsonl");
    let mut styles = std::io::BufWriter::new(
        std::fs::File::create(&styles_path)
            .with_context(|| format!("creating {}", styles_path.display()))?,
    );
    if let Some(sheet) = &args.sheet {
        if !sheet
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png"))
        {
            return Err(BadInput(format!("--sheet {}: a .png file", sheet.display())).into());
        }
    }
    let bar = super::progress_bar(args.count, "signs", quiet);
    let mut signs = Vec::new();
    let mut first_crops = Vec::new();
    for i in 0..args.count {
        let g = generate_sign(args.seed, i);
        let path = crops.join(format!("{}.png", g.key));
        g.crop
            .save(&path)
            .with_context(|| format!("writing {}", path.display()))?;
        writeln!(styles, "{}", style_record(&g))?;
        if args.sheet.is_some() && first_crops.len() < 12 {
            first_crops.push(g.crop.clone());
        }
        // The ground truth needs only the cues; drop the pixels as we go.
        signs.push(signnav::sim::sign_set::GeneratedSign {
            crop: image::RgbImage::new(g.crop.width(), g.crop.height()),
            ..g
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    styles.flush()?;
    if let Some(sheet) = &args.sheet {
        contact_sheet(&first_crops)
            .save(sheet)
            .with_context(|| format!("writing {}", sheet.display()))?;
    }
    let gt_path = args.out.join("gt_annotation.json");
    std::fs::write(&gt_path, serde_json::to_string(&ground_truth_json(&signs))?)
        .with_context(|| format!("writing {}", gt_path.display()))?;
    if !quiet {
        eprintln!(
            "{} signs in {} (ground truth {}); score a reader with \
             `signnav read {} --json --out PRED.json` then \
             `signnav eval recognition --gt {} --pred PRED.json`",
            args.count,
            crops.display(),
            gt_path.display(),
            crops.display(),
            gt_path.display()
        );
    }
    Ok(Outcome::Success)
}

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// The folder `signs generate` wrote.
    pub dir: PathBuf,
    /// A reader's predictions on its crops (`signnav read DIR/crops --out PRED.json`).
    #[arg(long)]
    pub pred: PathBuf,
    /// Write the report as Markdown here (it is printed either way).
    #[arg(long)]
    pub markdown: Option<PathBuf>,
}

/// Success counts of one group of signs.
#[derive(Default)]
struct Tally {
    signs: u32,
    fully_right: u32,
}

fn normalized(place: &str) -> String {
    place
        .to_uppercase()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect()
}

fn direction_set(cue: &signnav::cue::Cue) -> Vec<&'static str> {
    let mut d: Vec<&'static str> = cue.dir.iter().map(|d| d.label()).collect();
    d.sort_unstable();
    d
}

fn report(args: ReportArgs) -> anyhow::Result<Outcome> {
    use std::collections::BTreeMap;
    let styles_path = args.dir.join("styles.jsonl");
    super::run_files::RunFiles::new()
        .input("DIR", Some(&styles_path))
        .input("--pred", Some(&args.pred))
        .output("--markdown", args.markdown.as_deref())
        .check()?;
    let styles =
        signnav::input_file::read_to_string(&styles_path, signnav::input_file::MAX_TEXT_FILE_BYTES)
            .map_err(|e| BadInput(format!("cannot read {}: {e}", styles_path.display())))?;
    let pred_text =
        signnav::input_file::read_to_string(&args.pred, signnav::input_file::MAX_TEXT_FILE_BYTES)
            .map_err(|e| BadInput(format!("cannot read {}: {e}", args.pred.display())))?;
    let pred: BTreeMap<String, Vec<signnav::cue::Cue>> = serde_json::from_str(&pred_text)
        .map_err(|e| BadInput(format!("{}: not a readings file: {e}", args.pred.display())))?;
    let mut groups: BTreeMap<(String, String), Tally> = BTreeMap::new();
    let (mut places_read, mut directions_right, mut total) = (0u32, 0u32, Tally::default());
    for (i, line) in styles.lines().enumerate() {
        let record: serde_json::Value = serde_json::from_str(line)
            .map_err(|e| BadInput(format!("{} line {}: {e}", styles_path.display(), i + 1)))?;
        let key = record["key"].as_str().unwrap_or_default().to_string();
        let truth: Vec<signnav::cue::Cue> = serde_json::from_value(record["cues"].clone())
            .map_err(|e| BadInput(format!("{} line {}: {e}", styles_path.display(), i + 1)))?;
        let read = pred.get(&key).map(Vec::as_slice).unwrap_or(&[]);
        let mut all_right = true;
        for cue in &truth {
            let found = read
                .iter()
                .find(|r| normalized(&r.place) == normalized(&cue.place));
            match found {
                Some(r) => {
                    places_read += 1;
                    if direction_set(r) == direction_set(cue) {
                        directions_right += 1;
                    } else {
                        all_right = false;
                    }
                }
                None => all_right = false,
            }
        }
        total.signs += 1;
        total.fully_right += u32::from(all_right);
        // A style is a name ("arrow-before-text") or, with parameters, an object named by
        // its `kind` ({"kind": "solid", "shaft": 0.18, "head": 0.5}); files written before
        // held Rust's debug text ("Solid { shaft: 0.18, head: 0.5 }"), named by its first word.
        let text = |k: &str| match &record[k] {
            serde_json::Value::String(s) => s.split(' ').next().unwrap_or(s).to_string(),
            serde_json::Value::Object(o) => match o.get("kind") {
                Some(serde_json::Value::String(kind)) => kind.clone(),
                _ => "?".to_string(),
            },
            other => other.to_string(),
        };
        let occluded = record["side_occlusion"].as_f64().unwrap_or(0.0) > 0.0;
        let turned = record["yaw_deg"].as_f64().unwrap_or(0.0).abs() > 15.0;
        for (group, value) in [
            ("layout", text("layout")),
            ("arrow", text("arrow")),
            ("font", text("font")),
            (
                "colours",
                record["scheme"].as_str().unwrap_or("?").to_string(),
            ),
            ("bilingual", text("bilingual")),
            ("glare", text("glare")),
            ("occluded side", occluded.to_string()),
            ("turned > 15 deg", turned.to_string()),
        ] {
            let t = groups.entry((group.to_string(), value)).or_default();
            t.signs += 1;
            t.fully_right += u32::from(all_right);
        }
    }
    if total.signs == 0 {
        return Err(BadInput(format!("{} lists no signs", styles_path.display())).into());
    }
    let share = |a: u32, b: u32| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    let mut md = String::new();
    md.push_str(&format!(
        "Signs fully right (every cue's place and directions): {}/{} ({:.1}%)\n\n\
         Direction accuracy on places read right: {}/{} ({:.1}%)\n\n\
         | group | value | signs | fully right |\n|---|---|---:|---:|\n",
        total.fully_right,
        total.signs,
        100.0 * share(total.fully_right, total.signs),
        directions_right,
        places_read,
        100.0 * share(directions_right, places_read)
    ));
    for ((group, value), t) in &groups {
        md.push_str(&format!(
            "| {group} | {value} | {} | {:.2} |\n",
            t.signs,
            share(t.fully_right, t.signs)
        ));
    }
    out!("{md}")?;
    if let Some(path) = &args.markdown {
        std::fs::write(path, &md).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(Outcome::Success)
}
