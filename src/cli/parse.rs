//! `signnav parse IMAGE`: read one sign image with a VLM and print the voted reading. Also
//! home of the VLM flags that `mission --perception vlm` shares.

#[cfg(feature = "vlm")]
use crate::cli::stdout::outln;

use super::BadInput;
#[cfg(feature = "vlm")]
use super::Outcome;
#[cfg(feature = "vlm")]
use anyhow::Context;
use clap::Args;
#[cfg(feature = "vlm")]
use signnav::perception::vlm::VlmReader;
use signnav::perception::vlm::{Api, PromptTemplate, UsageHandle, VlmConfig};
use std::path::PathBuf;

/// VLM settings: a TOML file (`--vlm-config`) with flags on top. API keys come only from
/// the environment (`OPENAI_API_KEY`, `GEMINI_API_KEY`, or the variable the config names).
#[derive(Args, Debug, Clone, Default)]
pub struct VlmArgs {
    /// TOML file with VLM settings (api, endpoint, model, temperature, timeout_s, samples...).
    #[arg(long)]
    pub vlm_config: Option<PathBuf>,
    /// Which API to speak.
    #[arg(long, value_enum)]
    pub vlm: Option<Api>,
    /// Base URL, e.g. http://127.0.0.1:8000/v1 for a local vLLM or `signnav vlm-replay`.
    #[arg(long)]
    pub endpoint: Option<String>,
    /// Model name as the endpoint knows it (e.g. gemini-2.0-flash, gpt-4o).
    #[arg(long)]
    pub model: Option<String>,
    /// Answers sampled and voted per sign (default 5).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Sampling temperature of each answer (default 0.4: the votes need varied samples).
    #[arg(long, value_parser = super::shared_args::temperature)]
    pub temperature: Option<f64>,
    /// Per-request timeout in seconds.
    #[arg(long, value_parser = super::shared_args::positive_seconds)]
    pub timeout_s: Option<f64>,
    /// Prompt template (default: prompts/sign_parse.md, embedded).
    #[arg(long)]
    pub prompt: Option<PathBuf>,
    /// Write each sign's raw answers to DIR/<image sha256>.json, for `vlm-replay`.
    #[arg(long)]
    pub save_answers: Option<PathBuf>,
}

impl VlmArgs {
    #[cfg_attr(not(feature = "vlm"), allow(dead_code))] // read only by the VLM reader
    pub fn config(&self) -> Result<VlmConfig, BadInput> {
        let mut config = match &self.vlm_config {
            Some(path) => VlmConfig::load(path).map_err(|e| BadInput(e.to_string()))?,
            None => VlmConfig::default(),
        };
        if let Some(api) = self.vlm {
            if self.vlm_config.is_none() && self.model.is_none() && api == Api::Gemini {
                config.model = "gemini-2.0-flash".to_string();
            }
            config.api = api;
        }
        if let Some(e) = &self.endpoint {
            config.endpoint = Some(e.clone());
        }
        if let Some(m) = &self.model {
            config.model = m.clone();
        }
        if let Some(n) = self.samples {
            config.samples = n;
        }
        if let Some(t) = self.temperature {
            config.temperature = t;
        }
        if let Some(t) = self.timeout_s {
            config.timeout_s = t;
        }
        config.validate().map_err(|e| BadInput(e.to_string()))?;
        Ok(config)
    }

    #[cfg_attr(not(feature = "vlm"), allow(dead_code))] // read only by the VLM reader
    pub fn prompt(&self) -> Result<PromptTemplate, BadInput> {
        match &self.prompt {
            Some(path) => PromptTemplate::load(path).map_err(|e| BadInput(e.to_string())),
            None => Ok(PromptTemplate::builtin()),
        }
    }

    /// The VLM sign reader as a simulated or robot perception model (crops 640 px wide),
    /// with the prompt filled with the floor plan's `places`, and its usage tally.
    #[cfg(feature = "vlm")]
    pub fn perception(
        &self,
        places: &[String],
    ) -> Result<
        (
            Box<dyn signnav::sim::perception::PerceptionModel>,
            UsageHandle,
        ),
        BadInput,
    > {
        let reader = self.reader()?;
        let usage = reader.usage();
        let model = signnav::sim::perception::VlmPerception {
            prompt: self.prompt()?.fill(places),
            reader,
            crop_width_px: 640,
        };
        Ok((Box::new(model), usage))
    }

    /// In a build without `vlm`: the refusal, before any work.
    #[cfg(not(feature = "vlm"))]
    pub fn perception(
        &self,
        _: &[String],
    ) -> Result<
        (
            Box<dyn signnav::sim::perception::PerceptionModel>,
            UsageHandle,
        ),
        BadInput,
    > {
        Err(super::unbuilt("vlm perception", "vlm"))
    }

    /// A reader, or a [`BadInput`] naming what is missing.
    #[cfg(feature = "vlm")]
    pub fn reader(&self) -> Result<VlmReader, BadInput> {
        let mut reader = VlmReader::new(self.config()?).map_err(|e| BadInput(e.to_string()))?;
        if let Some(dir) = &self.save_answers {
            // Found out now, not after paying for the answers.
            std::fs::create_dir_all(dir).map_err(|e| {
                BadInput(format!(
                    "--save-answers {}: cannot create it: {e}",
                    dir.display()
                ))
            })?;
            reader.save_answers_to(dir.clone());
        }
        Ok(reader)
    }
}

#[cfg(feature = "vlm")]
#[derive(Args, Debug)]
pub struct ParseArgs {
    /// The sign image (PNG or JPEG), cropped to the sign.
    pub image: PathBuf,
    #[command(flatten)]
    pub vlm: VlmArgs,
    /// Floor plan whose place names go into the prompt.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Key sent in the x-signnav-sign header (a replay server may answer by it).
    #[arg(long)]
    pub sign_key: Option<String>,
}

#[cfg(feature = "vlm")]
pub fn run(args: ParseArgs) -> anyhow::Result<Outcome> {
    let size = std::fs::metadata(&args.image)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", args.image.display())))?
        .len();
    if size > signnav::limits::MAX_UPLOAD_BYTES {
        return Err(BadInput(format!(
            "{} is {size} bytes; a sign image to upload may be at most {} (crop it to the sign)",
            args.image.display(),
            signnav::limits::MAX_UPLOAD_BYTES
        ))
        .into());
    }
    let image = signnav::input_file::read(&args.image, signnav::limits::MAX_UPLOAD_BYTES)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", args.image.display())))?;
    let mime = match image::guess_format(&image) {
        Ok(image::ImageFormat::Png) => "image/png",
        Ok(image::ImageFormat::Jpeg) => "image/jpeg",
        _ => {
            return Err(BadInput(format!(
                "{} is neither a PNG nor a JPEG image",
                args.image.display()
            ))
            .into())
        }
    };
    // Magic bytes are not an image: it must decode before anything is uploaded.
    if let Err(e) = image::load_from_memory(&image) {
        return Err(BadInput(format!(
            "{} does not decode as an image: {e}",
            args.image.display()
        ))
        .into());
    }
    let places = super::map_place_names(args.map.as_deref())?;
    let prompt = args.vlm.prompt()?.fill(&places);
    let mut reader = args.vlm.reader()?;
    let reading = reader
        .read(&prompt, &image, mime, args.sign_key.as_deref())
        .with_context(|| format!("parsing {}", args.image.display()))?;
    let out = serde_json::json!({
        "image": args.image.display().to_string(),
        "reading": reading,
        "usage": reader.usage().snapshot(),
    });
    outln!("{}", serde_json::to_string_pretty(&out)?)?;
    if let Some(e) = reader.save_failure() {
        // Asked for and not done: an error even under -q.
        eprintln!("error: {e}");
        return Ok(Outcome::Failed);
    }
    Ok(if reading.cues.is_empty() {
        Outcome::Failed
    } else {
        Outcome::Success
    })
}
