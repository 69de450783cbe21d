//! One HTTP client for either API: per-request timeout, retries with exponential backoff
//! and full jitter on 408/429/5xx, connection errors, timeouts and unreadable bodies,
//! honouring `Retry-After`; a semaphore bounds the requests in flight.

use super::wire::{completion_from_body, request_body, Api, Completion, ImagePrompt};
use super::VlmConfig;
use rand::Rng;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime};
use tokio::sync::Semaphore;

/// The header carrying a sign's key (its dataset crop name or `sign-<id>`), so a replay
/// server can answer by sign when the image alone does not identify it. Real servers
/// ignore it.
pub const SIGN_KEY_HEADER: &str = "x-signnav-sign";
/// Response header saying how the replay server found its answer (the client counts
/// answers by it).
pub const ANSWERED_BY_HEADER: &str = "x-signnav-answered-by";

/// Why a request failed, after its retries.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum VlmError {
    #[error("no API key: set the environment variable {variable} (or point --endpoint at a local server)")]
    MissingApiKey { variable: String },
    #[error("{url}: no answer within {timeout_s} s ({attempts} attempts)")]
    Timeout {
        url: String,
        timeout_s: f64,
        attempts: u32,
    },
    #[error("{url}: cannot connect: {reason} ({attempts} attempts)")]
    Connect {
        url: String,
        reason: String,
        attempts: u32,
    },
    #[error("{url}: HTTP {status}: {message} ({attempts} attempts)")]
    Status {
        url: String,
        status: u16,
        message: String,
        attempts: u32,
    },
    #[error("{url}: unusable response: {reason} ({attempts} attempts)")]
    BadResponse {
        url: String,
        reason: String,
        attempts: u32,
    },
    #[error("{url}: rate limited, and the server asks to wait {retry_after_s} s, more than the {max_wait_s} s allowed")]
    RetryAfterTooLong {
        url: String,
        retry_after_s: f64,
        max_wait_s: f64,
    },
    #[error("VLM endpoint skipped: the circuit breaker is open after {failures} failures in a row (next try in {retry_in_s:.1} s)")]
    CircuitOpen { failures: u32, retry_in_s: f64 },
    #[error("cannot build the HTTP client: {0}")]
    Client(String),
}

impl VlmError {
    /// Whether this says the endpoint is unwell (counts toward the circuit breaker), as
    /// opposed to a request it answered but refused.
    pub fn is_endpoint_failure(&self) -> bool {
        match self {
            VlmError::Timeout { .. }
            | VlmError::Connect { .. }
            | VlmError::BadResponse { .. }
            | VlmError::RetryAfterTooLong { .. } => true,
            VlmError::Status { status, .. } => *status == 408 || *status == 429 || *status >= 500,
            VlmError::MissingApiKey { .. } | VlmError::CircuitOpen { .. } | VlmError::Client(_) => {
                false
            }
        }
    }
}

/// A finished request: the answer and what it cost.
#[derive(Clone, Debug)]
pub struct CallOutcome {
    pub completion: Completion,
    /// How a `vlm-replay` server found the answer (`key`, `image-hash`,
    /// `image-content`), when it says.
    pub answered_by: Option<String>,
    /// Wall time of the attempt that succeeded.
    pub latency: Duration,
    pub attempts: u32,
}

/// An API key, never printed.
#[derive(Clone)]
struct ApiKey(String);

impl std::fmt::Debug for ApiKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ApiKey(<redacted>)")
    }
}

#[derive(Debug)]
pub struct VlmClient {
    http: reqwest::Client,
    config: VlmConfig,
    url: String,
    /// `url` as it may be printed (user information and query values hidden).
    shown_url: String,
    api_key: Option<ApiKey>,
    in_flight: Arc<Semaphore>,
}

impl VlmClient {
    /// A client for `config`. The API key comes from the configured environment variable;
    /// it is required only for the public endpoints (local servers need none).
    pub fn new(config: VlmConfig) -> Result<Self, VlmError> {
        let variable = config
            .api_key_env
            .clone()
            .unwrap_or_else(|| config.api.default_key_variable().to_string());
        let api_key = std::env::var(&variable)
            .ok()
            .filter(|k| !k.trim().is_empty())
            .map(ApiKey);
        if api_key.is_none() && config.endpoint.is_none() {
            return Err(VlmError::MissingApiKey { variable });
        }
        let base = config
            .endpoint
            .clone()
            .unwrap_or_else(|| config.api.default_endpoint().to_string());
        // A key travels only encrypted, or to this machine, unless the user says otherwise.
        let api_key = match api_key {
            Some(_) if !config.allow_insecure_key && !key_safe_to_send(&base) => {
                tracing::warn!(
                    "not sending the API key from {variable} to {}: plain HTTP to another \
                     host (use https, a loopback endpoint, or allow_insecure_key = true)",
                    super::endpoint_url::redacted(&base)
                );
                None
            }
            key => key,
        };
        let url = config.api.request_url(&base, &config.model);
        let http = reqwest::Client::builder()
            .connect_timeout(Duration::from_secs_f64(config.timeout_s.clamp(0.05, 30.0)))
            .user_agent(concat!("signnav/", env!("CARGO_PKG_VERSION")))
            .build()
            .map_err(|e| VlmError::Client(e.to_string()))?;
        Ok(VlmClient {
            http,
            in_flight: Arc::new(Semaphore::new(config.max_concurrent.max(1))),
            config,
            shown_url: super::endpoint_url::redacted(&url),
            url,
            api_key,
        })
    }

    /// The request URL as it may be printed (user information and query values hidden).
    pub fn shown_url(&self) -> &str {
        &self.shown_url
    }

    pub fn config(&self) -> &VlmConfig {
        &self.config
    }

    /// Sends one request, retrying what is worth retrying.
    pub async fn complete(
        &self,
        prompt: &str,
        image: &[u8],
        mime_type: &str,
        sign_key: Option<&str>,
    ) -> Result<CallOutcome, VlmError> {
        let body = request_body(
            self.config.api,
            &ImagePrompt {
                prompt,
                image,
                mime_type,
                model: &self.config.model,
                temperature: self.config.temperature,
                max_output_tokens: self.config.max_output_tokens,
            },
        );
        let timeout = Duration::from_secs_f64(self.config.timeout_s);
        let mut attempt: u32 = 0;
        loop {
            attempt += 1;
            let started = Instant::now();
            let result = {
                // Released before any backoff sleep, so waiting does not hold a slot.
                let _permit = self
                    .in_flight
                    .acquire()
                    .await
                    .map_err(|e| VlmError::Client(e.to_string()))?;
                self.attempt(&body, sign_key, timeout, attempt).await
            };
            let failure = match result {
                Ok((completion, answered_by)) => {
                    return Ok(CallOutcome {
                        completion,
                        answered_by,
                        latency: started.elapsed(),
                        attempts: attempt,
                    })
                }
                Err(failure) => failure,
            };
            if !failure.retryable || attempt > self.config.max_retries {
                return Err(failure.error);
            }
            let wait = match failure.retry_after {
                Some(wait) if wait.as_secs_f64() > self.config.backoff_max_s => {
                    return Err(VlmError::RetryAfterTooLong {
                        url: self.shown_url.clone(),
                        retry_after_s: wait.as_secs_f64(),
                        max_wait_s: self.config.backoff_max_s,
                    })
                }
                Some(wait) => wait,
                None => self.backoff(attempt),
            };
            tracing::debug!(
                attempt,
                wait_ms = wait.as_millis() as u64,
                error = %failure.error,
                "VLM request failed; retrying"
            );
            tokio::time::sleep(wait).await;
        }
    }

    /// Full jitter: uniform in [0, min(max, initial * 2^(attempt-1))].
    fn backoff(&self, attempt: u32) -> Duration {
        let cap = (self.config.backoff_initial_s * 2f64.powi(attempt as i32 - 1))
            .min(self.config.backoff_max_s)
            .max(0.0);
        Duration::from_secs_f64(rand::rng().random_range(0.0..=cap))
    }

    async fn attempt(
        &self,
        body: &serde_json::Value,
        sign_key: Option<&str>,
        timeout: Duration,
        attempts: u32,
    ) -> Result<(Completion, Option<String>), Failure> {
        let mut request = self.http.post(&self.url).timeout(timeout).json(body);
        if let Some(key) = &self.api_key {
            request = match self.config.api {
                Api::Openai => request.bearer_auth(&key.0),
                Api::Gemini => request.header("x-goog-api-key", &key.0),
            };
        }
        if let Some(sign) = sign_key {
            request = request.header(SIGN_KEY_HEADER, sign);
        }
        let url = || self.shown_url.clone();
        let transport = |e: reqwest::Error| {
            let error = if e.is_timeout() {
                VlmError::Timeout {
                    url: url(),
                    timeout_s: self.config.timeout_s,
                    attempts,
                }
            } else if e.is_connect() {
                VlmError::Connect {
                    url: url(),
                    reason: innermost_reason(&e),
                    attempts,
                }
            } else {
                VlmError::BadResponse {
                    url: url(),
                    reason: innermost_reason(&e),
                    attempts,
                }
            };
            Failure {
                error,
                retryable: true,
                retry_after: None,
            }
        };
        let response = request.send().await.map_err(transport)?;
        let status = response.status().as_u16();
        let retry_after = response
            .headers()
            .get(reqwest::header::RETRY_AFTER)
            .and_then(|v| v.to_str().ok())
            .and_then(parse_retry_after);
        let answered_by = response
            .headers()
            .get(ANSWERED_BY_HEADER)
            .and_then(|v| v.to_str().ok())
            .filter(|v| v.len() <= 32)
            .map(str::to_string);
        let bytes = read_capped(response, crate::limits::MAX_VLM_RESPONSE_BYTES)
            .await
            .map_err(|e| match e {
                BodyError::Transport(e) => transport(e),
                BodyError::TooLarge => Failure {
                    error: VlmError::Status {
                        url: url(),
                        status,
                        message: format!(
                            "the response body is over {} bytes; refused",
                            crate::limits::MAX_VLM_RESPONSE_BYTES
                        ),
                        attempts,
                    },
                    retryable: false,
                    retry_after: None,
                },
            })?;
        if !(200..300).contains(&status) {
            let message = serde_json::from_slice::<serde_json::Value>(&bytes)
                .ok()
                .and_then(|v| {
                    v.pointer("/error/message")
                        .and_then(|m| m.as_str())
                        .map(str::to_string)
                })
                .unwrap_or_else(|| excerpt(&String::from_utf8_lossy(&bytes)));
            // A server may echo the request (headers included): never print a key.
            let message = redact(&message, self.api_key.as_ref().map(|k| k.0.as_str()));
            return Err(Failure {
                error: VlmError::Status {
                    url: url(),
                    status,
                    message,
                    attempts,
                },
                retryable: status == 408 || status == 429 || status >= 500,
                retry_after,
            });
        }
        let value: serde_json::Value = serde_json::from_slice(&bytes).map_err(|e| Failure {
            error: VlmError::BadResponse {
                url: url(),
                reason: format!(
                    "body is not JSON ({e}): {}",
                    redact(
                        &excerpt(&String::from_utf8_lossy(&bytes)),
                        self.api_key.as_ref().map(|k| k.0.as_str())
                    )
                ),
                attempts,
            },
            // A cut-off or garbled body is usually a transient fault of the server.
            retryable: true,
            retry_after: None,
        })?;
        completion_from_body(self.config.api, &value)
            .map(|c| (c, answered_by))
            .map_err(|e| Failure {
                error: VlmError::BadResponse {
                    url: url(),
                    reason: e.to_string(),
                    attempts,
                },
                retryable: false,
                retry_after: None,
            })
    }
}

enum BodyError {
    Transport(reqwest::Error),
    TooLarge,
}

/// The body, chunk by chunk, refusing it once it passes `max_bytes` (an endless body
/// would otherwise fill memory).
async fn read_capped(
    mut response: reqwest::Response,
    max_bytes: usize,
) -> Result<Vec<u8>, BodyError> {
    if response
        .content_length()
        .is_some_and(|n| n > max_bytes as u64)
    {
        return Err(BodyError::TooLarge);
    }
    let mut body = Vec::new();
    while let Some(chunk) = response.chunk().await.map_err(BodyError::Transport)? {
        if body.len() + chunk.len() > max_bytes {
            return Err(BodyError::TooLarge);
        }
        body.extend_from_slice(&chunk);
    }
    Ok(body)
}

struct Failure {
    error: VlmError,
    retryable: bool,
    retry_after: Option<Duration>,
}

/// `Retry-After` as delta-seconds or an HTTP date.
pub(crate) fn parse_retry_after(value: &str) -> Option<Duration> {
    let value = value.trim();
    if let Ok(seconds) = value.parse::<f64>() {
        // A hostile server may send any number: clamp it, never panic on it.
        return (seconds >= 0.0)
            .then(|| crate::limits::clamped_seconds(seconds, crate::limits::MAX_SERVER_WAIT_S));
    }
    let when = httpdate::parse_http_date(value).ok()?;
    Some(
        when.duration_since(SystemTime::now())
            .unwrap_or(Duration::ZERO),
    )
}

fn innermost_reason(e: &(dyn std::error::Error + 'static)) -> String {
    let mut source = e;
    while let Some(inner) = source.source() {
        source = inner;
    }
    source.to_string()
}

/// Whether a key may be sent to `base`: HTTPS, or plain HTTP to loopback.
fn key_safe_to_send(base: &str) -> bool {
    if base.starts_with("https://") {
        return true;
    }
    let Some(rest) = base.strip_prefix("http://") else {
        return false;
    };
    let authority = rest.split(['/', '?', '#']).next().unwrap_or("");
    let host = authority.rsplit('@').next().unwrap_or("");
    let host = if let Some(v6) = host.strip_prefix('[') {
        v6.split(']').next().unwrap_or("")
    } else {
        host.split(':').next().unwrap_or("")
    };
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// `text` with anything that looks like a credential replaced: the key itself, bearer
/// tokens, and `sk-`/`AIza`-style keys (a server may reflect the request's headers).
pub(crate) fn redact(text: &str, key: Option<&str>) -> String {
    let mut out = match key.filter(|k| k.len() >= 4) {
        Some(k) => text.replace(k, "[redacted]"),
        None => text.to_string(),
    };
    let words: Vec<String> = out.split_whitespace().map(str::to_string).collect();
    let mut previous_bearer = false;
    for w in words {
        let bare = w.trim_matches(|c: char| !c.is_ascii_alphanumeric() && c != '-' && c != '_');
        let looks_like_key = (bare.starts_with("sk-") && bare.len() > 8)
            || (bare.starts_with("AIza") && bare.len() > 20)
            || (previous_bearer && bare.len() >= 8);
        if looks_like_key {
            out = out.replace(bare, "[redacted]");
        }
        previous_bearer = bare.eq_ignore_ascii_case("bearer");
    }
    out
}

fn excerpt(s: &str) -> String {
    let mut out: String = s.trim().chars().take(160).collect();
    if s.trim().chars().count() > 160 {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod redaction_tests {
    use super::*;

    #[test]
    fn keys_are_sent_only_over_https_or_to_loopback() {
        for safe in [
            "https://api.openai.com/v1",
            "http://127.0.0.1:8011/v1",
            "http://localhost:11434/v1",
            "http://[::1]:8000/v1",
            "http://user@127.0.0.2/v1",
        ] {
            assert!(key_safe_to_send(safe), "{safe}");
        }
        for unsafe_ in [
            "http://10.0.0.5:8000/v1",
            "http://127.0.0.1.evil.example/v1",
            "http://localhost.example/v1",
            "ftp://127.0.0.1/",
        ] {
            assert!(!key_safe_to_send(unsafe_), "{unsafe_}");
        }
    }

    #[test]
    fn reflected_credentials_are_redacted() {
        let key = "sk-proj-abcdef0123456789";
        let body = format!("bad request: Authorization: Bearer {key} and x-goog-api-key AIzaSyA1234567890abcdefghij");
        let out = redact(&body, Some(key));
        assert!(!out.contains("abcdef0123456789"), "{out}");
        assert!(!out.contains("AIzaSyA1234567890"), "{out}");
        assert!(out.contains("bad request"), "{out}");
        assert_eq!(redact("model not found", None), "model not found");
        assert!(!redact("Bearer tok_0123456789", None).contains("tok_0123456789"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn retry_after_reads_seconds_and_dates() {
        assert_eq!(parse_retry_after("2"), Some(Duration::from_secs(2)));
        assert_eq!(parse_retry_after(" 0.5 "), Some(Duration::from_millis(500)));
        assert_eq!(parse_retry_after("-1"), None);
        assert_eq!(parse_retry_after("soon"), None);
        let past = httpdate::fmt_http_date(SystemTime::now() - Duration::from_secs(60));
        assert_eq!(parse_retry_after(&past), Some(Duration::ZERO));
        let future = httpdate::fmt_http_date(SystemTime::now() + Duration::from_secs(120));
        let wait = parse_retry_after(&future).unwrap();
        assert!(wait > Duration::from_secs(100) && wait <= Duration::from_secs(120));
    }

    #[test]
    fn public_endpoints_need_a_key_and_local_ones_do_not() {
        let config = VlmConfig {
            api_key_env: Some("SIGNNAV_TEST_KEY_THAT_IS_NOT_SET".into()),
            ..VlmConfig::default()
        };
        assert!(matches!(
            VlmClient::new(config.clone()),
            Err(VlmError::MissingApiKey { .. })
        ));
        let local = VlmConfig {
            endpoint: Some("http://127.0.0.1:9/v1".into()),
            ..config
        };
        assert!(VlmClient::new(local).is_ok());
        assert_eq!(
            format!("{:?}", ApiKey("sk-secret".into())),
            "ApiKey(<redacted>)"
        );
    }
}
