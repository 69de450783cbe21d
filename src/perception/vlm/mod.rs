//! Reading signs with vision-language models, as the paper's best parser does: a structured
//! prompt (`prompts/`), several sampled answers per sign over an OpenAI-compatible or Gemini
//! endpoint, answers parsed whatever their shape, and a vote.
//!
//! [`VlmReader`] is the blocking face the simulator and the CLI use: it owns a small tokio
//! runtime, runs the samples of one sign concurrently (bounded), caches voted readings by
//! image + prompt + model, and keeps a circuit breaker so a dead endpoint makes the parse
//! fail fast (the tree goes on exploring) instead of costing a timeout per sign.
//!
//! The reader itself is `reader` (feature `vlm`, as are the HTTP client and the replay
//! server); the configuration, prompt template, usage tally, wire formats, answers and
//! votes build without it (the evaluation and recordings use them).

pub mod answer;
#[cfg(feature = "vlm")]
mod breaker;
#[cfg(feature = "vlm")]
pub(crate) mod client;
#[cfg(all(feature = "vlm", feature = "onnx"))]
pub(crate) mod content_reader;
pub mod endpoint_url;
#[cfg(feature = "vlm")]
mod reader;
#[cfg(all(feature = "vlm", feature = "onnx"))]
pub mod replay_server;
pub(crate) mod vote;
pub mod wire;

pub use answer::{parse_answer, ParsedAnswer};
#[cfg(feature = "vlm")]
pub use client::{VlmClient, VlmError, SIGN_KEY_HEADER};
#[cfg(feature = "vlm")]
pub use reader::VlmReader;
pub use vote::{vote, VotedCue};
pub use wire::Api;

/// Counted here, declared with the mission report it goes into (the core crate).
pub use crate::mission::report::VlmUsage;
use crate::stats::percentile;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Everything configurable about a VLM reader; loadable from a TOML file
/// (`--vlm-config`), with flags overriding. API keys are never part of it: only the name
/// of the environment variable that holds one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VlmConfig {
    pub api: Api,
    /// Base URL (`http://127.0.0.1:8000/v1` for vLLM, `http://127.0.0.1:11434/v1` for
    /// Ollama...). Unset: the API's public endpoint, which needs a key.
    pub endpoint: Option<String>,
    pub model: String,
    pub temperature: f64,
    /// Per HTTP request.
    pub timeout_s: f64,
    /// Answers sampled per sign and voted over.
    pub samples: usize,
    /// Requests in flight at once.
    pub max_concurrent: usize,
    /// Retries after the first attempt of each request.
    pub max_retries: u32,
    pub backoff_initial_s: f64,
    /// Longest wait between attempts; a `Retry-After` asking for more gives up instead.
    pub backoff_max_s: f64,
    /// Failed signs in a row that open the circuit breaker.
    pub breaker_failures: u32,
    pub breaker_cooldown_s: f64,
    /// Environment variable holding the API key (default `OPENAI_API_KEY` or `GEMINI_API_KEY`).
    pub api_key_env: Option<String>,
    pub max_output_tokens: u32,
    /// Send the API key over plain HTTP to a host that is not this machine. Off: the key
    /// goes only to `https://` endpoints and to loopback.
    pub allow_insecure_key: bool,
}

impl Default for VlmConfig {
    fn default() -> Self {
        VlmConfig {
            api: Api::Openai,
            endpoint: None,
            model: "gpt-4o".to_string(),
            temperature: 0.4,
            timeout_s: 30.0,
            samples: 5,
            max_concurrent: 4,
            max_retries: 3,
            backoff_initial_s: 0.5,
            backoff_max_s: 20.0,
            breaker_failures: 3,
            breaker_cooldown_s: 30.0,
            api_key_env: None,
            allow_insecure_key: false,
            max_output_tokens: 1024,
        }
    }
}

/// Why a VLM configuration or prompt was refused. A key that may have been typed into a
/// config file is never part of a message.
#[derive(Debug, thiserror::Error)]
pub enum VlmConfigError {
    #[error("cannot read {what} {}: {source}", path.display())]
    Read {
        what: &'static str,
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("VLM config {}{}: {message}{key_hint}", path.display(), line.map(|l| format!(" line {l}")).unwrap_or_default())]
    Toml {
        path: PathBuf,
        line: Option<usize>,
        message: String,
        key_hint: &'static str,
    },
    /// A setting out of its range (the message names it and says what it must be).
    #[error("VLM {0}")]
    Invalid(String),
    #[error("prompt {}: {problem}", path.display())]
    Prompt { path: PathBuf, problem: String },
}

impl VlmConfig {
    /// Reads a TOML config file.
    pub fn load(path: &Path) -> Result<VlmConfig, VlmConfigError> {
        let text =
            crate::input_file::read_to_string(path, crate::input_file::MAX_SETTINGS_FILE_BYTES)
                .map_err(|source| VlmConfigError::Read {
                    what: "VLM config",
                    path: path.to_path_buf(),
                    source,
                })?;
        // toml's own message quotes the offending line, which may hold a key someone
        // typed in: say where and what, never the text.
        let config: VlmConfig = toml::from_str(&text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].lines().count().max(1));
            let key_hint =
                if e.message().contains("api_key") && !e.message().contains("api_key_env") {
                    "; API keys are read from the environment only (api_key_env names the variable)"
                } else {
                    ""
                };
            VlmConfigError::Toml {
                path: path.to_path_buf(),
                line,
                message: e.message().to_string(),
                key_hint,
            }
        })?;
        config.validate().map(|()| config)
    }

    pub fn validate(&self) -> Result<(), VlmConfigError> {
        self.check_settings().map_err(VlmConfigError::Invalid)
    }

    /// The first setting out of its range, said without the "VLM " prefix.
    fn check_settings(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} must be a positive number, got {v}"))
            }
        };
        positive("timeout_s", self.timeout_s)?;
        positive("backoff_max_s", self.backoff_max_s)?;
        positive("breaker_cooldown_s", self.breaker_cooldown_s)?;
        // Each becomes a Duration: bounded, so none can overflow one.
        let bounded = |name: &str, v: f64, min: f64, max: f64| {
            crate::limits::seconds(name, v, min, max)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        bounded("timeout_s", self.timeout_s, 0.01, 3600.0)?;
        bounded("backoff_initial_s", self.backoff_initial_s, 0.0, 3600.0)?;
        bounded("backoff_max_s", self.backoff_max_s, 0.001, 3600.0)?;
        bounded(
            "breaker_cooldown_s",
            self.breaker_cooldown_s,
            0.001,
            86_400.0,
        )?;
        if !(self.temperature.is_finite() && (0.0..=2.0).contains(&self.temperature)) {
            return Err(format!(
                "VLM temperature must be in 0..=2, got {}",
                self.temperature
            ));
        }
        if self.samples == 0 || self.samples > 64 {
            return Err(format!("samples must be 1..=64, got {}", self.samples));
        }
        // Each retry waits up to backoff_max_s: an unbounded count is a run without end.
        if self.max_retries > MAX_RETRIES {
            return Err(format!(
                "max_retries must be at most {MAX_RETRIES}, got {}",
                self.max_retries
            ));
        }
        if self.max_concurrent == 0 || self.max_concurrent > 64 {
            return Err(format!(
                "max_concurrent must be 1..=64, got {}",
                self.max_concurrent
            ));
        }
        if let Some(name) = &self.api_key_env {
            let is_name = !name.is_empty()
                && name.len() <= 128
                && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                && !name.starts_with(|c: char| c.is_ascii_digit());
            if !is_name {
                // It may be a key pasted in the wrong place: never echo it.
                return Err(
                    "api_key_env must name an environment variable (letters, digits \
                            and _), not hold a key; the value is not shown"
                        .to_string(),
                );
            }
        }
        if self.model.trim().is_empty() {
            return Err("model must not be empty".to_string());
        }
        if let Some(endpoint) = &self.endpoint {
            let shown = endpoint_url::redacted(endpoint);
            if !(endpoint.starts_with("http://") || endpoint.starts_with("https://")) {
                return Err(format!(
                    "VLM endpoint must be an http(s) URL, got {shown:?}"
                ));
            }
            if let Some(what) = endpoint_url::credential_in(endpoint) {
                // URLs end up in logs and reports: a key goes in the environment.
                return Err(format!(
                    "VLM endpoint {shown} holds a credential ({what}): put the key in an \
                     environment variable and name it with api_key_env; the value is not shown"
                ));
            }
        }
        Ok(())
    }
}

/// Most retries of one request a config may ask for.
pub const MAX_RETRIES: u32 = 20;

/// The built-in prompt (`prompts/sign_parse.md`).
pub const DEFAULT_PROMPT: &str = include_str!("../../../prompts/sign_parse.md");
/// Symbol names the prompt gives as examples (from the benchmark's annotation guide).
pub const SYMBOL_EXAMPLES: &str = include_str!("../../../prompts/symbol_examples.txt");

/// A prompt template with `{{symbol_examples}}` and `{{known_places}}` placeholders.
#[derive(Clone, Debug, PartialEq)]
pub struct PromptTemplate {
    pub text: String,
}

impl PromptTemplate {
    pub fn builtin() -> Self {
        PromptTemplate {
            text: DEFAULT_PROMPT.to_string(),
        }
    }

    /// Loads a template, rejecting placeholders it would leave unfilled.
    pub fn load(path: &Path) -> Result<Self, VlmConfigError> {
        let text =
            crate::input_file::read_to_string(path, crate::input_file::MAX_SETTINGS_FILE_BYTES)
                .map_err(|source| VlmConfigError::Read {
                    what: "prompt",
                    path: path.to_path_buf(),
                    source,
                })?;
        let template = PromptTemplate { text };
        template.check().map_err(|problem| VlmConfigError::Prompt {
            path: path.to_path_buf(),
            problem,
        })?;
        Ok(template)
    }

    fn check(&self) -> Result<(), String> {
        let mut rest = self.text.as_str();
        while let Some(start) = rest.find("{{") {
            let after = &rest[start + 2..];
            let end = after
                .find("}}")
                .ok_or_else(|| "a '{{' placeholder is never closed".to_string())?;
            let name = after[..end].trim();
            if !matches!(name, "symbol_examples" | "known_places") {
                return Err(format!(
                    "unknown placeholder {{{{{name}}}}} (known: symbol_examples, known_places)"
                ));
            }
            rest = &after[end + 2..];
        }
        Ok(())
    }

    /// The prompt with placeholders filled. `known_places` are the floor plan's names
    /// (the parser may prefer their spellings); none gives an empty line.
    pub fn fill(&self, known_places: &[String]) -> String {
        let examples: Vec<&str> = SYMBOL_EXAMPLES
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect();
        let examples = examples
            .iter()
            .map(|e| format!("\"{e}\""))
            .collect::<Vec<_>>()
            .join(", ");
        let places = if known_places.is_empty() {
            String::new()
        } else {
            format!(
                "Places in this building include: {}. When a name on the sign is one of \
                 these, use this spelling.\n",
                known_places.join(", ")
            )
        };
        self.text
            .replace("{{symbol_examples}}", &examples)
            .replace("{{ symbol_examples }}", &examples)
            .replace("{{known_places}}", &places)
            .replace("{{ known_places }}", &places)
    }
}

/// A sign read by voting over sampled answers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VotedReading {
    pub cues: Vec<VotedCue>,
    /// Answers requested and answers received (some requests may have failed).
    pub samples: usize,
    pub answered: usize,
    /// Raw answer texts, kept for replay (`vlm-replay --answers`).
    pub answers: Vec<String>,
    /// Per-sample problems: failed requests, unreadable answers, bad cues.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub errors: Vec<String>,
}

#[derive(Debug, Default)]
struct Tally {
    usage: VlmUsage,
    latencies_ms: Vec<f64>,
}

/// A shared view of a reader's usage, readable after the reader moved into a world.
#[derive(Clone, Debug)]
pub struct UsageHandle(Arc<Mutex<Tally>>);

impl UsageHandle {
    pub fn snapshot(&self) -> VlmUsage {
        let tally = match self.0.lock() {
            Ok(t) => t,
            Err(poisoned) => poisoned.into_inner(),
        };
        let mut usage = tally.usage.clone();
        let mut sorted = tally.latencies_ms.clone();
        sorted.sort_by(f64::total_cmp);
        usage.latency_ms_median = percentile(&sorted, 0.5);
        usage.latency_ms_p95 = percentile(&sorted, 0.95);
        usage.latency_ms_max = sorted.last().copied();
        usage
    }
}

/// Hex SHA-256 of image bytes: the key recorded answers are filed under.
pub fn image_sha256(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_prompt_fills_every_placeholder() {
        let t = PromptTemplate::builtin();
        t.check().unwrap();
        let filled = t.fill(&["Tower B".to_string(), "Radiology".to_string()]);
        assert!(!filled.contains("{{"), "{filled}");
        assert!(filled.contains("\"DEFIBRILLATOR\""));
        assert!(filled.contains("Tower B, Radiology"));
        for label in ["straight-left", "back-right", "locational", "down-left"] {
            assert!(filled.contains(label), "prompt lacks {label}");
        }
    }

    #[test]
    fn unknown_placeholders_are_rejected() {
        let t = PromptTemplate {
            text: "read {{sign}}".into(),
        };
        assert!(t.check().unwrap_err().contains("sign"));
    }

    #[test]
    fn config_files_are_validated() {
        let bad = VlmConfig {
            samples: 0,
            ..VlmConfig::default()
        };
        assert!(bad.validate().is_err());
        let parsed: VlmConfig =
            toml::from_str("api = \"gemini\"\nmodel = \"gemini-2.0-flash\"\nsamples = 3").unwrap();
        assert_eq!(parsed.api, Api::Gemini);
        assert_eq!(parsed.samples, 3);
        assert_eq!(parsed.timeout_s, 30.0);
        assert!(toml::from_str::<VlmConfig>("api_key = \"sk-secret\"").is_err());
    }
}
