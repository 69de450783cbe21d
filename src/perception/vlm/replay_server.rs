//! `signnav vlm-replay`: a local HTTP server that speaks both wire formats and answers from
//! recorded responses, so tests, offline replays and `rendered` missions run without a
//! model. A request is looked up by the `x-signnav-sign` header (a sign's dataset crop
//! name or `sign-<id>`), then by the SHA-256 of its image. Keys with several recorded
//! answers serve them in turn, one per request, as repeated samples of a real model would.

use super::client::SIGN_KEY_HEADER;
pub use super::content_reader::ContentReader;
use super::image_sha256;
use super::wire::{error_body, prompt_and_image_of_request, response_body, Api};
use axum::body::Bytes;
use axum::extract::State;
use axum::http::{HeaderMap, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

#[derive(Debug, thiserror::Error)]
pub enum AnswerBookError {
    #[error("cannot read answers {path}: {reason}")]
    Read { path: String, reason: String },
    #[error("answers {path}: {reason}")]
    Format { path: String, reason: String },
}

/// Recorded answers by key.
#[derive(Clone, Debug, Default)]
pub struct AnswerBook {
    pub by_key: HashMap<String, Vec<String>>,
}

impl AnswerBook {
    /// Loads answers from
    /// - a folder of `<key>.json` files (a JSON string, a list of strings, or an object with
    ///   an `answers` list, as `--save-answers` writes) and `<key>.txt` files (one answer);
    /// - a JSON file holding the released predictions (a list of objects with
    ///   `voted response` and `frame_path`/`image`; the key is the image's file stem, i.e.
    ///   the crop name), or an object mapping keys to answers as above.
    pub fn load(path: &Path) -> Result<AnswerBook, AnswerBookError> {
        let shown = path.display().to_string();
        let read_err = |e: std::io::Error| AnswerBookError::Read {
            path: shown.clone(),
            reason: e.to_string(),
        };
        let mut book = AnswerBook::default();
        if path.is_dir() {
            let mut entries: Vec<_> = std::fs::read_dir(path)
                .map_err(read_err)?
                .filter_map(Result::ok)
                .map(|e| e.path())
                .collect();
            entries.sort();
            for file in entries {
                let (Some(stem), Some(ext)) = (
                    file.file_stem().and_then(|s| s.to_str()),
                    file.extension().and_then(|s| s.to_str()),
                ) else {
                    continue;
                };
                let text = crate::input_file::read_to_string(
                    &file,
                    crate::input_file::MAX_TEXT_FILE_BYTES,
                )
                .map_err(|e| AnswerBookError::Read {
                    path: file.display().to_string(),
                    reason: e.to_string(),
                })?;
                let answers = match ext {
                    "txt" => vec![text],
                    "json" => {
                        let value: Value =
                            serde_json::from_str(&text).map_err(|e| AnswerBookError::Format {
                                path: file.display().to_string(),
                                reason: e.to_string(),
                            })?;
                        answers_of(&value).map_err(|reason| AnswerBookError::Format {
                            path: file.display().to_string(),
                            reason,
                        })?
                    }
                    _ => continue,
                };
                book.by_key.insert(stem.to_string(), answers);
            }
        } else {
            let text =
                crate::input_file::read_to_string(path, crate::input_file::MAX_TEXT_FILE_BYTES)
                    .map_err(read_err)?;
            let value: Value =
                serde_json::from_str(&text).map_err(|e| AnswerBookError::Format {
                    path: shown.clone(),
                    reason: e.to_string(),
                })?;
            match value {
                Value::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        let answer = item.get("voted response").and_then(Value::as_str);
                        let image = item
                            .get("frame_path")
                            .or_else(|| item.get("image"))
                            .and_then(Value::as_str);
                        let (Some(answer), Some(image)) = (answer, image) else {
                            return Err(AnswerBookError::Format {
                                path: shown,
                                reason: format!(
                                    "item {i} lacks \"voted response\" or \"frame_path\""
                                ),
                            });
                        };
                        let stem = Path::new(image)
                            .file_stem()
                            .and_then(|s| s.to_str())
                            .unwrap_or(image);
                        book.by_key
                            .entry(stem.to_string())
                            .or_default()
                            .push(answer.to_string());
                    }
                }
                Value::Object(map) => {
                    for (key, v) in &map {
                        let answers = answers_of(v).map_err(|reason| AnswerBookError::Format {
                            path: shown.clone(),
                            reason: format!("key {key:?}: {reason}"),
                        })?;
                        book.by_key.insert(key.clone(), answers);
                    }
                }
                _ => {
                    return Err(AnswerBookError::Format {
                        path: shown,
                        reason: "expected a list of predictions or an object of answers".into(),
                    })
                }
            }
        }
        if book.by_key.is_empty() {
            return Err(AnswerBookError::Format {
                path: path.display().to_string(),
                reason: "no answers found".to_string(),
            });
        }
        Ok(book)
    }

    /// Adds an answer for every sign of the floor plan not answered yet, keyed by
    /// [`crate::floorplan::SignFeature::replay_key`]: the sign's recorded `reading` (a real
    /// parser's) when it has one, else its printed cues, written as the released Python-dict
    /// answers are. Returns how many were added.
    pub fn add_floor_plan_signs(&mut self, plan: &crate::floorplan::FloorPlan) -> usize {
        let mut added = 0;
        for sign in &plan.signs {
            let key = sign.replay_key();
            if self.by_key.contains_key(&key) {
                continue;
            }
            let cues = sign.reading.as_ref().unwrap_or(&sign.cues);
            self.by_key.insert(key, vec![released_style_answer(cues)]);
            added += 1;
        }
        added
    }

    pub fn len(&self) -> usize {
        self.by_key.len()
    }

    pub fn is_empty(&self) -> bool {
        self.by_key.is_empty()
    }
}

/// Cues as `{'S': {...}, 'T': {...}}`, the shape of the released Gemini answers.
pub fn released_style_answer(cues: &[crate::cue::Cue]) -> String {
    let group = |label: crate::cue::Label| {
        cues.iter()
            .filter(|c| c.label == label)
            .map(|c| {
                let dirs: Vec<String> = c
                    .dir
                    .iter()
                    .map(|d| format!("'{}'", d.label().to_uppercase()))
                    .collect();
                let dir = if dirs.len() == 1 {
                    dirs[0].clone()
                } else {
                    format!("[{}]", dirs.join(", "))
                };
                format!(
                    "'{}': {dir}",
                    c.place.replace('\\', "\\\\").replace('\'', "\\'")
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{{'S': {{{}}}, 'T': {{{}}}}}",
        group(crate::cue::Label::Symbol),
        group(crate::cue::Label::Text)
    )
}

fn answers_of(value: &Value) -> Result<Vec<String>, String> {
    let list = match value {
        Value::String(s) => return Ok(vec![s.clone()]),
        Value::Array(items) => items,
        Value::Object(map) => match map.get("answers") {
            Some(Value::Array(items)) => items,
            _ => return Err("an object of answers needs an \"answers\" list".into()),
        },
        _ => return Err("answers must be a string or a list of strings".into()),
    };
    let answers: Vec<String> = list
        .iter()
        .map(|a| a.as_str().map(str::to_string))
        .collect::<Option<_>>()
        .ok_or_else(|| "answers must be strings".to_string())?;
    if answers.is_empty() {
        return Err("an empty list of answers".into());
    }
    Ok(answers)
}

/// The server's state: the book and per-key turn counters.
#[derive(Debug)]
pub struct ReplayState {
    book: AnswerBook,
    turns: Mutex<HashMap<String, usize>>,
    served: AtomicUsize,
    missed: AtomicUsize,
    /// Reads an image it has no key or hash for, to find the board it shows.
    by_content: Option<Mutex<ContentReader>>,
    /// A planned outage (for fault tests): the server answers 503 while it lasts.
    outage: Option<PlannedOutage>,
    /// When the first request came: the outage's clock starts there.
    first_request_at: std::sync::OnceLock<std::time::Instant>,
    refused: AtomicUsize,
}

/// An endpoint outage the replay server plays: from `after_s` seconds after its first
/// request, for `lasting_s` seconds, every request gets `503 Service Unavailable` (what a
/// real endpoint does when it is overloaded or restarting).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedOutage {
    pub after_s: f64,
    pub lasting_s: f64,
}

impl PlannedOutage {
    /// Seconds of the outage still to come at `t_s` after the first request, if it is on.
    pub fn left_s(&self, t_s: f64) -> Option<f64> {
        let end_s = self.after_s + self.lasting_s;
        (t_s >= self.after_s && t_s < end_s).then_some(end_s - t_s)
    }
}

impl ReplayState {
    pub fn new(book: AnswerBook) -> Arc<Self> {
        ReplayState::build(book, None, None)
    }

    /// A state that also answers images by their content (see [`ContentReader`]).
    pub fn with_content_reader(book: AnswerBook, reader: ContentReader) -> Arc<Self> {
        ReplayState::build(book, Some(reader), None)
    }

    /// A state with an optional content reader and an optional planned outage.
    pub fn build(
        book: AnswerBook,
        reader: Option<ContentReader>,
        outage: Option<PlannedOutage>,
    ) -> Arc<Self> {
        Arc::new(ReplayState {
            book,
            turns: Mutex::new(HashMap::new()),
            served: AtomicUsize::new(0),
            by_content: reader.map(Mutex::new),
            missed: AtomicUsize::new(0),
            outage,
            first_request_at: std::sync::OnceLock::new(),
            refused: AtomicUsize::new(0),
        })
    }

    /// Requests refused by the planned outage.
    pub fn refused(&self) -> usize {
        self.refused.load(Ordering::Relaxed)
    }

    /// Seconds of the planned outage still to come, while it is on.
    fn outage_left_s(&self) -> Option<f64> {
        let outage = self.outage?;
        let first = *self.first_request_at.get_or_init(std::time::Instant::now);
        outage.left_s(first.elapsed().as_secs_f64())
    }

    pub fn served(&self) -> usize {
        self.served.load(Ordering::Relaxed)
    }

    pub fn missed(&self) -> usize {
        self.missed.load(Ordering::Relaxed)
    }

    fn next_answer(&self, keys: &[String]) -> Option<String> {
        let key = keys.iter().find(|k| self.book.by_key.contains_key(*k))?;
        let answers = self.book.by_key.get(key)?;
        let mut turns = match self.turns.lock() {
            Ok(t) => t,
            Err(poisoned) => poisoned.into_inner(),
        };
        let turn = turns.entry(key.clone()).or_insert(0);
        let answer = answers[*turn % answers.len()].clone();
        *turn += 1;
        Some(answer)
    }
}

/// The routes: OpenAI-style `/v1/chat/completions` (and `/chat/completions`), Gemini-style
/// `/v1beta/models/{model}:generateContent`, and `GET /health`.
pub fn router(state: Arc<ReplayState>) -> Router {
    Router::new()
        .route("/v1/chat/completions", post(openai))
        .route("/chat/completions", post(openai))
        .route("/v1beta/models/{*model_method}", post(gemini))
        .route("/v1/models/{*model_method}", post(gemini))
        .route("/health", get(health))
        .with_state(state)
}

/// Serves until the listener fails.
pub async fn serve(
    listener: tokio::net::TcpListener,
    state: Arc<ReplayState>,
) -> std::io::Result<()> {
    axum::serve(listener, router(state)).await
}

async fn health(State(state): State<Arc<ReplayState>>) -> Json<Value> {
    Json(serde_json::json!({
        "status": "ok",
        "keys": state.book.len(),
        "served": state.served(),
        "missed": state.missed(),
        "refused": state.refused(),
    }))
}

async fn openai(
    State(state): State<Arc<ReplayState>>,
    headers: HeaderMap,
    body: Bytes,
) -> Response {
    answer(&state, Api::Openai, None, &headers, &body)
}

async fn gemini(
    State(state): State<Arc<ReplayState>>,
    axum::extract::Path(model_method): axum::extract::Path<String>,
    headers: HeaderMap,
    body: Bytes,
) -> Response {
    let Some(model) = model_method.strip_suffix(":generateContent") else {
        return error(
            StatusCode::NOT_FOUND,
            &format!("unknown method {model_method:?}"),
        );
    };
    answer(
        &state,
        Api::Gemini,
        Some(model.to_string()),
        &headers,
        &body,
    )
}

fn answer(
    state: &ReplayState,
    api: Api,
    model: Option<String>,
    headers: &HeaderMap,
    body: &[u8],
) -> Response {
    if let Some(left_s) = state.outage_left_s() {
        state.refused.fetch_add(1, Ordering::Relaxed);
        return error(
            StatusCode::SERVICE_UNAVAILABLE,
            &format!("planned outage: back in {left_s:.0} s"),
        );
    }
    let request: Value = match serde_json::from_slice(body) {
        Ok(v) => v,
        Err(e) => return error(StatusCode::BAD_REQUEST, &format!("body is not JSON: {e}")),
    };
    let (_prompt, image) = match prompt_and_image_of_request(api, &request) {
        Ok(parts) => parts,
        Err(e) => return error(StatusCode::BAD_REQUEST, &e.to_string()),
    };
    let model = model
        .or_else(|| {
            request
                .get("model")
                .and_then(Value::as_str)
                .map(str::to_string)
        })
        .unwrap_or_else(|| "replay".to_string());
    let mut keys = Vec::new();
    if let Some(sign) = headers.get(SIGN_KEY_HEADER).and_then(|v| v.to_str().ok()) {
        keys.push(sign.to_string());
    }
    let hash = image_sha256(&image);
    keys.push(hash.clone());
    // How the answer was found, told in a header so a client can report it: by the key
    // the client sent, by the exact image, or by reading the image.
    let mut answered = state.next_answer(&keys).map(|text| {
        let how = if state.book.by_key.contains_key(&keys[0]) && keys.len() > 1 {
            "key"
        } else {
            "image-hash"
        };
        (text, how)
    });
    let mut content_miss = None;
    if answered.is_none() {
        if let Some(reader) = &state.by_content {
            let key = match reader.lock() {
                Ok(mut r) => r.board_in(&image),
                Err(_) => Err("the content reader failed earlier".into()),
            };
            match key {
                Ok(k) => {
                    answered = state
                        .next_answer(std::slice::from_ref(&k))
                        .map(|text| (text, "image-content"));
                    if answered.is_none() {
                        content_miss = Some(format!("it shows board {k}, which has no answer"));
                    }
                }
                Err(why) => content_miss = Some(why),
            }
        }
    }
    match answered {
        Some((text, how)) => {
            state.served.fetch_add(1, Ordering::Relaxed);
            let mut response =
                (StatusCode::OK, Json(response_body(api, &model, &text))).into_response();
            response.headers_mut().insert(
                ANSWERED_BY_HEADER,
                axum::http::HeaderValue::from_static(how),
            );
            response
        }
        None => {
            state.missed.fetch_add(1, Ordering::Relaxed);
            let sign = keys.len().gt(&1).then(|| format!("sign {:?} or ", keys[0]));
            error(
                StatusCode::NOT_FOUND,
                &format!(
                    "no recorded answer for {}image sha256 {hash}{}",
                    sign.unwrap_or_default(),
                    content_miss.map(|m| format!(" ({m})")).unwrap_or_default()
                ),
            )
        }
    }
}

pub use super::client::ANSWERED_BY_HEADER;

fn error(status: StatusCode, message: &str) -> Response {
    (status, Json(error_body(status.as_u16(), message))).into_response()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_planned_outage_is_on_from_its_start_for_its_length() {
        let outage = PlannedOutage {
            after_s: 10.0,
            lasting_s: 60.0,
        };
        assert_eq!(outage.left_s(9.9), None);
        assert_eq!(outage.left_s(10.0), Some(60.0));
        assert_eq!(outage.left_s(40.0), Some(30.0));
        assert_eq!(outage.left_s(70.0), None);
    }

    #[test]
    fn released_predictions_are_keyed_by_crop_name() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/sign-understanding/gemini-2.0-flash_recognition.json");
        let book = AnswerBook::load(&path).unwrap();
        assert_eq!(
            book.by_key
                .get("IMG_0049_frame_0003_0")
                .map(|a| a[0].as_str()),
            Some("{'S': {}, 'T': {'EXIT': 'LEFT'}}")
        );
        assert!(book.len() > 150);
    }

    #[test]
    fn floor_plan_answers_parse_back_to_the_cues() {
        let plan =
            crate::floorplan::parse_floor_plan(crate::floorplan::DEFAULT_MAP_GEOJSON, "h").unwrap();
        let mut book = AnswerBook::default();
        assert_eq!(book.add_floor_plan_signs(&plan), plan.signs.len());
        for sign in &plan.signs {
            let answer = &book.by_key[&sign.replay_key()][0];
            let parsed = crate::perception::vlm::parse_answer(answer);
            let mut want = sign.reading.clone().unwrap_or(sign.cues.clone());
            let mut got = parsed.cues.clone();
            want.sort();
            got.sort();
            assert_eq!(got, want, "{answer}");
        }
    }

    #[test]
    fn turns_cycle_through_recorded_samples() {
        let mut book = AnswerBook::default();
        book.by_key
            .insert("k".into(), vec!["a".to_string(), "b".to_string()]);
        let state = ReplayState::new(book);
        let keys = ["k".to_string()];
        let got: Vec<_> = (0..3).filter_map(|_| state.next_answer(&keys)).collect();
        assert_eq!(got, ["a", "b", "a"]);
        assert_eq!(state.next_answer(&["other".to_string()]), None);
    }
}
