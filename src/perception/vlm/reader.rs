//! The blocking VLM sign reader (feature `vlm`): a small tokio runtime of its own around
//! [`VlmClient`], the circuit breaker, the answer cache and the usage tally.

use super::breaker::CircuitBreaker;
use super::*;
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// The blocking sign reader.
pub struct VlmReader {
    runtime: tokio::runtime::Runtime,
    client: Arc<VlmClient>,
    breaker: CircuitBreaker,
    cache: HashMap<String, VotedReading>,
    save_answers: Option<PathBuf>,
    save_failure: Option<String>,
    tally: Arc<Mutex<Tally>>,
}

impl VlmReader {
    pub fn new(config: VlmConfig) -> Result<Self, VlmError> {
        config
            .validate()
            .map_err(|e| VlmError::Client(e.to_string()))?;
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| VlmError::Client(format!("cannot start the async runtime: {e}")))?;
        let breaker = CircuitBreaker::new(
            config.breaker_failures,
            Duration::from_secs_f64(config.breaker_cooldown_s),
        );
        let tally = Tally {
            usage: VlmUsage {
                api: config.api.name().to_string(),
                model: config.model.clone(),
                ..VlmUsage::default()
            },
            latencies_ms: Vec::new(),
        };
        let client = VlmClient::new(config)?;
        Ok(VlmReader {
            runtime,
            client: Arc::new(client),
            breaker,
            cache: HashMap::new(),
            save_answers: None,
            save_failure: None,
            tally: Arc::new(Mutex::new(tally)),
        })
    }

    /// Also write each sign's raw answers to `DIR/<image sha256>.json`, the layout
    /// `signnav vlm-replay --answers DIR` serves.
    /// The first failure to save answers (`save_answers_to`), if any.
    pub fn save_failure(&self) -> Option<&str> {
        self.save_failure.as_deref()
    }

    pub fn save_answers_to(&mut self, dir: PathBuf) {
        self.save_answers = Some(dir);
    }

    pub fn usage(&self) -> UsageHandle {
        UsageHandle(Arc::clone(&self.tally))
    }

    pub fn config(&self) -> &VlmConfig {
        self.client.config()
    }

    /// Reads one sign image: `samples` concurrent requests, parsed and voted. Fails when
    /// no request got an answer, or at once while the circuit breaker is open.
    pub fn read(
        &mut self,
        prompt: &str,
        image: &[u8],
        mime_type: &str,
        sign_key: Option<&str>,
    ) -> Result<VotedReading, VlmError> {
        let config = self.client.config().clone();
        let image_hash = image_sha256(image);
        let cache_key = {
            let mut h = Sha256::new();
            for part in [
                config.api.name().as_bytes(),
                config.model.as_bytes(),
                &config.temperature.to_le_bytes(),
                &(config.samples as u64).to_le_bytes(),
                prompt.as_bytes(),
                image_hash.as_bytes(),
            ] {
                h.update((part.len() as u64).to_le_bytes());
                h.update(part);
            }
            hex(&h.finalize())
        };
        self.with_tally(|t| t.usage.signs += 1);
        if let Some(hit) = self.cache.get(&cache_key) {
            self.with_tally(|t| t.usage.cache_hits += 1);
            return Ok(hit.clone());
        }
        if let Err(left) = self.breaker.check(Instant::now()) {
            self.with_tally(|t| t.usage.circuit_open_skips += 1);
            return Err(VlmError::CircuitOpen {
                failures: self.breaker.consecutive_failures(),
                retry_in_s: left.as_secs_f64(),
            });
        }
        let prompt: Arc<str> = Arc::from(prompt);
        let image: Arc<[u8]> = Arc::from(image);
        let mime: Arc<str> = Arc::from(mime_type);
        let key: Option<Arc<str>> = sign_key.map(Arc::from);
        let client = Arc::clone(&self.client);
        let results = self.runtime.block_on(async move {
            let mut set = tokio::task::JoinSet::new();
            for index in 0..config.samples {
                let (client, prompt, image, mime, key) = (
                    Arc::clone(&client),
                    Arc::clone(&prompt),
                    Arc::clone(&image),
                    Arc::clone(&mime),
                    key.clone(),
                );
                set.spawn(async move {
                    let r = client
                        .complete(&prompt, &image, &mime, key.as_deref())
                        .await;
                    (index, r)
                });
            }
            let mut results = Vec::with_capacity(config.samples);
            while let Some(joined) = set.join_next().await {
                match joined {
                    Ok(r) => results.push(r),
                    Err(e) => results.push((
                        usize::MAX,
                        Err(VlmError::Client(format!("request task failed: {e}"))),
                    )),
                }
            }
            // Answer order, not completion order: voting ties must not depend on timing.
            results.sort_by_key(|(i, _)| *i);
            results
        });
        let mut parsed = Vec::new();
        let mut answers = Vec::new();
        let mut errors = Vec::new();
        let mut first_error: Option<VlmError> = None;
        for (index, result) in results {
            match result {
                Ok(outcome) => {
                    self.with_tally(|t| {
                        t.usage.requests += 1;
                        t.usage.attempts += outcome.attempts as usize;
                        t.usage.prompt_tokens += outcome.completion.prompt_tokens;
                        t.usage.completion_tokens += outcome.completion.completion_tokens;
                        t.latencies_ms.push(outcome.latency.as_secs_f64() * 1e3);
                        if let Some(how) = &outcome.answered_by {
                            *t.usage.answered_by.entry(how.clone()).or_insert(0) += 1;
                        }
                    });
                    let answer = parse_answer(&outcome.completion.text);
                    for e in &answer.errors {
                        errors.push(format!("sample {}: {e}", index + 1));
                    }
                    if !answer.is_unreadable() {
                        parsed.push(answer);
                    }
                    answers.push(outcome.completion.text);
                }
                Err(error) => {
                    let attempts = match &error {
                        VlmError::Timeout { attempts, .. }
                        | VlmError::Connect { attempts, .. }
                        | VlmError::Status { attempts, .. }
                        | VlmError::BadResponse { attempts, .. } => *attempts as usize,
                        _ => 1,
                    };
                    self.with_tally(|t| {
                        t.usage.requests += 1;
                        t.usage.failed_requests += 1;
                        t.usage.attempts += attempts;
                    });
                    errors.push(format!("sample {}: {error}", index.saturating_add(1)));
                    first_error.get_or_insert(error);
                }
            }
        }
        if answers.is_empty() {
            let error = first_error.unwrap_or_else(|| VlmError::Client("no samples".into()));
            if error.is_endpoint_failure() {
                self.breaker.record_failure(Instant::now());
            }
            return Err(error);
        }
        self.breaker.record_success();
        let reading = VotedReading {
            cues: vote(&parsed),
            samples: config.samples,
            answered: answers.len(),
            answers,
            errors,
        };
        if let Some(dir) = &self.save_answers {
            let path = dir.join(format!("{image_hash}.json"));
            let body = serde_json::json!({"answers": reading.answers, "sign": sign_key});
            if let Err(e) =
                std::fs::create_dir_all(dir).and_then(|()| std::fs::write(&path, body.to_string()))
            {
                tracing::warn!("cannot save VLM answers to {}: {e}", path.display());
                self.save_failure.get_or_insert_with(|| {
                    format!("cannot save VLM answers to {}: {e}", path.display())
                });
            }
        }
        self.cache.insert(cache_key, reading.clone());
        Ok(reading)
    }

    /// One raw answer to an arbitrary prompt (detection, say): breaker and usage as for
    /// [`VlmReader::read`], no voting, no cache.
    pub fn ask(
        &mut self,
        prompt: &str,
        image: &[u8],
        mime_type: &str,
        sign_key: Option<&str>,
    ) -> Result<String, VlmError> {
        if let Err(left) = self.breaker.check(Instant::now()) {
            self.with_tally(|t| t.usage.circuit_open_skips += 1);
            return Err(VlmError::CircuitOpen {
                failures: self.breaker.consecutive_failures(),
                retry_in_s: left.as_secs_f64(),
            });
        }
        let client = Arc::clone(&self.client);
        let result = self
            .runtime
            .block_on(async move { client.complete(prompt, image, mime_type, sign_key).await });
        match result {
            Ok(outcome) => {
                self.breaker.record_success();
                self.with_tally(|t| {
                    t.usage.requests += 1;
                    t.usage.attempts += outcome.attempts as usize;
                    t.usage.prompt_tokens += outcome.completion.prompt_tokens;
                    t.usage.completion_tokens += outcome.completion.completion_tokens;
                    t.latencies_ms.push(outcome.latency.as_secs_f64() * 1e3);
                });
                Ok(outcome.completion.text)
            }
            Err(error) => {
                if error.is_endpoint_failure() {
                    self.breaker.record_failure(Instant::now());
                }
                self.with_tally(|t| {
                    t.usage.requests += 1;
                    t.usage.failed_requests += 1;
                });
                Err(error)
            }
        }
    }

    fn with_tally(&self, f: impl FnOnce(&mut Tally)) {
        match self.tally.lock() {
            Ok(mut t) => f(&mut t),
            Err(poisoned) => f(&mut poisoned.into_inner()),
        }
    }
}
