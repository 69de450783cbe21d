//! `signnav vlm-replay`: serve recorded VLM answers over both wire formats on loopback.

use crate::cli::stdout::outln;

use super::{BadInput, Outcome};
use anyhow::Context;
use clap::Args;
use signnav::perception::vlm::replay_server::{serve, AnswerBook, ContentReader, ReplayState};
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct VlmReplayArgs {
    /// Port to listen on (0 picks a free one and prints it).
    #[arg(long, default_value_t = 8011)]
    pub port: u16,
    /// Address to bind; loopback unless you mean to serve other machines.
    #[arg(long, default_value = "127.0.0.1")]
    pub bind: std::net::IpAddr,
    /// Answers: a folder of <key>.json/.txt files, the released predictions JSON, or an
    /// object of key -> answer(s).
    #[arg(long, required_unless_present = "map")]
    pub answers: Option<PathBuf>,
    /// Also answer every sign of this floor plan (its recorded reading, else its cues),
    /// so `mission --perception vlm` can run against this server.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// With --map: answer only by key or exact image, never by reading the image's text
    /// (by default an image with neither is OCR'd and matched to the plan's boards).
    #[arg(long)]
    pub no_content: bool,
    /// Play an endpoint outage (fault tests): from this many seconds after the first
    /// request, answer every request with 503 for `--outage-for-s`.
    #[arg(long, requires = "outage_for_s", value_parser = super::shared_args::seconds_up_to_a_day)]
    pub outage_after_s: Option<f64>,
    /// How long the played outage lasts, seconds.
    #[arg(long, requires = "outage_after_s", value_parser = super::shared_args::seconds_up_to_a_day)]
    pub outage_for_s: Option<f64>,
}

pub fn run(args: VlmReplayArgs, quiet: bool) -> anyhow::Result<Outcome> {
    let mut book = match &args.answers {
        Some(path) => AnswerBook::load(path).map_err(|e| BadInput(e.to_string()))?,
        None => AnswerBook::default(),
    };
    let mut content = None;
    if let Some(path) = &args.map {
        let plan = super::load_map(Some(path))?.plan;
        book.add_floor_plan_signs(&plan);
        if !args.no_content {
            match signnav::perception::ocr::OcrEngine::load(&signnav::onnx_runtime::models_dir()) {
                Ok(ocr) => content = Some(ContentReader::new(ocr, &plan)),
                Err(e) if !quiet => {
                    eprintln!("vlm-replay: answering by key and image hash only: {e}")
                }
                Err(_) => {}
            }
        }
    }
    let keys = book.len();
    let reads = if content.is_some() {
        ", and images without either by their text"
    } else {
        ""
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the async runtime")?;
    runtime.block_on(async move {
        let listener = tokio::net::TcpListener::bind((args.bind, args.port))
            .await
            .with_context(|| format!("binding {}:{}", args.bind, args.port))?;
        let address = listener.local_addr()?;
        if !quiet {
            eprintln!(
                "vlm-replay: {keys} recorded keys{reads} on http://{address} \
                 (OpenAI: /v1/chat/completions, Gemini: /v1beta/models/M:generateContent)"
            );
        }
        // The bound address on stdout, for scripts that asked for port 0.
        outln!("http://{address}")?;
        let outage =
            args.outage_after_s
                .zip(args.outage_for_s)
                .map(|(after_s, lasting_s)| {
                    signnav::perception::vlm::replay_server::PlannedOutage { after_s, lasting_s }
                });
        let state = ReplayState::build(book, content, outage);
        serve(listener, state).await.context("serving")?;
        Ok(Outcome::Success)
    })
}
