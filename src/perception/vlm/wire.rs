//! The two wire formats, both directions: requests our clients send and the answers they
//! read, and the same from the server side for `signnav vlm-replay`. Kept in one place so
//! the client and the replay server cannot drift apart.
//!
//! - OpenAI-compatible chat completions (`POST {base}/chat/completions`): one user message
//!   whose content is a text part and an `image_url` part holding a base64 data URL. vLLM,
//!   llama.cpp server and Ollama accept the same body.
//! - Gemini `generateContent` (`POST {base}/v1beta/models/{model}:generateContent`): one
//!   user content with a text part and an `inline_data` part (the REST API also accepts
//!   camelCase `inlineData`/`mimeType`, so the server side reads both).

use base64::Engine;
use serde::{Deserialize, Serialize};
use serde_json::{json, Value};

/// Which API a client speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Api {
    /// OpenAI-compatible chat completions.
    Openai,
    /// Google Gemini generateContent.
    Gemini,
}

impl Api {
    pub fn name(self) -> &'static str {
        match self {
            Api::Openai => "openai",
            Api::Gemini => "gemini",
        }
    }

    /// The environment variable the API key is read from unless configured otherwise.
    pub fn default_key_variable(self) -> &'static str {
        match self {
            Api::Openai => "OPENAI_API_KEY",
            Api::Gemini => "GEMINI_API_KEY",
        }
    }

    /// The public endpoint, used when none is configured.
    pub fn default_endpoint(self) -> &'static str {
        match self {
            Api::Openai => "https://api.openai.com/v1",
            Api::Gemini => "https://generativelanguage.googleapis.com",
        }
    }

    /// The full URL for `model` given a base URL. A base that already ends with the
    /// method path is used as it is.
    pub fn request_url(self, base: &str, model: &str) -> String {
        // A query (`?api-version=...`) stays after the path the API adds.
        let (base, query) = super::endpoint_url::split_query(base);
        let base = base.trim_end_matches('/');
        let url = match self {
            Api::Openai if base.ends_with("/chat/completions") => base.to_string(),
            Api::Openai => format!("{base}/chat/completions"),
            Api::Gemini if base.contains(":generateContent") => base.to_string(),
            Api::Gemini if base.ends_with("/v1beta") || base.ends_with("/v1") => {
                format!("{base}/models/{model}:generateContent")
            }
            Api::Gemini => format!("{base}/v1beta/models/{model}:generateContent"),
        };
        format!("{url}{query}")
    }
}

/// What one request asks.
#[derive(Clone, Debug)]
pub struct ImagePrompt<'a> {
    pub prompt: &'a str,
    pub image: &'a [u8],
    pub mime_type: &'a str,
    pub model: &'a str,
    pub temperature: f64,
    pub max_output_tokens: u32,
}

/// The model's text and the token counts the server reported.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Completion {
    pub text: String,
    pub prompt_tokens: u64,
    pub completion_tokens: u64,
}

/// A response body that does not have the shape of the API's answer.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{0}")]
pub struct WireError(pub String);

pub fn request_body(api: Api, request: &ImagePrompt<'_>) -> Value {
    let image_b64 = base64::engine::general_purpose::STANDARD.encode(request.image);
    match api {
        Api::Openai => json!({
            "model": request.model,
            "temperature": request.temperature,
            "max_tokens": request.max_output_tokens,
            "messages": [{
                "role": "user",
                "content": [
                    {"type": "text", "text": request.prompt},
                    {"type": "image_url", "image_url": {
                        "url": format!("data:{};base64,{image_b64}", request.mime_type)
                    }}
                ]
            }]
        }),
        Api::Gemini => json!({
            "contents": [{
                "role": "user",
                "parts": [
                    {"text": request.prompt},
                    {"inline_data": {"mime_type": request.mime_type, "data": image_b64}}
                ]
            }],
            "generationConfig": {
                "temperature": request.temperature,
                "maxOutputTokens": request.max_output_tokens,
                "candidateCount": 1
            }
        }),
    }
}

/// The first answer in a response body.
pub fn completion_from_body(api: Api, body: &Value) -> Result<Completion, WireError> {
    if let Some(message) = body.pointer("/error/message").and_then(Value::as_str) {
        return Err(WireError(format!(
            "the server reported an error: {message}"
        )));
    }
    match api {
        Api::Openai => {
            let choice = body
                .pointer("/choices/0")
                .ok_or_else(|| WireError("no choices in the response".to_string()))?;
            let content = choice.pointer("/message/content");
            let text = match content {
                Some(Value::String(s)) => s.clone(),
                // Some servers answer with content parts.
                Some(Value::Array(parts)) => parts
                    .iter()
                    .filter_map(|p| p.get("text").and_then(Value::as_str))
                    .collect::<Vec<_>>()
                    .join(""),
                Some(Value::Null) | None => {
                    return Err(WireError(format!(
                        "the choice has no message content (finish_reason {})",
                        choice.get("finish_reason").unwrap_or(&Value::Null)
                    )))
                }
                Some(other) => return Err(WireError(format!("message content is {other}"))),
            };
            Ok(Completion {
                text,
                prompt_tokens: count(body, "/usage/prompt_tokens"),
                completion_tokens: count(body, "/usage/completion_tokens"),
            })
        }
        Api::Gemini => {
            let candidate = body.pointer("/candidates/0").ok_or_else(|| {
                let why = body
                    .pointer("/promptFeedback/blockReason")
                    .and_then(Value::as_str)
                    .map(|r| format!(" (prompt blocked: {r})"))
                    .unwrap_or_default();
                WireError(format!("no candidates in the response{why}"))
            })?;
            let parts = candidate
                .pointer("/content/parts")
                .and_then(Value::as_array)
                .ok_or_else(|| {
                    WireError(format!(
                        "the candidate has no content parts (finishReason {})",
                        candidate.get("finishReason").unwrap_or(&Value::Null)
                    ))
                })?;
            let text = parts
                .iter()
                .filter_map(|p| p.get("text").and_then(Value::as_str))
                .collect::<Vec<_>>()
                .join("");
            Ok(Completion {
                text,
                prompt_tokens: count(body, "/usageMetadata/promptTokenCount"),
                completion_tokens: count(body, "/usageMetadata/candidatesTokenCount"),
            })
        }
    }
}

fn count(body: &Value, pointer: &str) -> u64 {
    body.pointer(pointer).and_then(Value::as_u64).unwrap_or(0)
}

/// Server side: the prompt text and the decoded image of a request body.
pub fn prompt_and_image_of_request(api: Api, body: &Value) -> Result<(String, Vec<u8>), WireError> {
    let mut prompt = String::new();
    let mut image_b64: Option<String> = None;
    match api {
        Api::Openai => {
            let messages = body
                .get("messages")
                .and_then(Value::as_array)
                .ok_or_else(|| WireError("the request has no messages".to_string()))?;
            for message in messages {
                match message.get("content") {
                    Some(Value::String(s)) => prompt.push_str(s),
                    Some(Value::Array(parts)) => {
                        for part in parts {
                            if let Some(t) = part.get("text").and_then(Value::as_str) {
                                prompt.push_str(t);
                            }
                            if let Some(url) =
                                part.pointer("/image_url/url").and_then(Value::as_str)
                            {
                                let data = url.split_once(";base64,").map(|(_, d)| d);
                                image_b64 = Some(
                                    data.ok_or_else(|| {
                                        WireError("image_url is not a base64 data URL".into())
                                    })?
                                    .to_string(),
                                );
                            }
                        }
                    }
                    _ => {}
                }
            }
        }
        Api::Gemini => {
            let contents = body
                .get("contents")
                .and_then(Value::as_array)
                .ok_or_else(|| WireError("the request has no contents".to_string()))?;
            for part in contents
                .iter()
                .filter_map(|c| c.get("parts").and_then(Value::as_array))
                .flatten()
            {
                if let Some(t) = part.get("text").and_then(Value::as_str) {
                    prompt.push_str(t);
                }
                let inline = part.get("inline_data").or_else(|| part.get("inlineData"));
                if let Some(data) = inline.and_then(|i| i.get("data")).and_then(Value::as_str) {
                    image_b64 = Some(data.to_string());
                }
            }
        }
    }
    let image_b64 = image_b64.ok_or_else(|| WireError("the request has no image".to_string()))?;
    let image = base64::engine::general_purpose::STANDARD
        .decode(image_b64.trim())
        .map_err(|e| WireError(format!("the image is not valid base64: {e}")))?;
    Ok((prompt, image))
}

/// Server side: a response body carrying `text`.
pub fn response_body(api: Api, model: &str, text: &str) -> Value {
    // Token counts are rough (4 characters a token); replay has no tokenizer.
    let completion_tokens = text.len().div_ceil(4) as u64;
    match api {
        Api::Openai => json!({
            "id": "chatcmpl-signnav-replay",
            "object": "chat.completion",
            "model": model,
            "choices": [{
                "index": 0,
                "message": {"role": "assistant", "content": text},
                "finish_reason": "stop"
            }],
            "usage": {"prompt_tokens": 0, "completion_tokens": completion_tokens,
                      "total_tokens": completion_tokens}
        }),
        Api::Gemini => json!({
            "candidates": [{
                "content": {"role": "model", "parts": [{"text": text}]},
                "finishReason": "STOP",
                "index": 0
            }],
            "usageMetadata": {"promptTokenCount": 0, "candidatesTokenCount": completion_tokens,
                              "totalTokenCount": completion_tokens},
            "modelVersion": model
        }),
    }
}

/// Server side: an error body in the API's shape.
pub fn error_body(code: u16, message: &str) -> Value {
    // Both APIs put a human-readable message at `error.message`.
    json!({"error": {"code": code, "message": message}})
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A query an endpoint needs (`?api-version=`) stays after the path the API adds.
    #[test]
    fn a_query_in_the_endpoint_follows_the_added_path() {
        assert_eq!(
            Api::Openai.request_url("https://h/openai/v1/?api-version=2024-02-01", "m"),
            "https://h/openai/v1/chat/completions?api-version=2024-02-01"
        );
        assert_eq!(
            Api::Gemini.request_url("https://h/v1beta?alt=json", "g"),
            "https://h/v1beta/models/g:generateContent?alt=json"
        );
        assert_eq!(
            Api::Openai.request_url("http://127.0.0.1:9/v1", "m"),
            "http://127.0.0.1:9/v1/chat/completions"
        );
    }

    #[test]
    fn requests_round_trip_through_the_server_side_reader() {
        for api in [Api::Openai, Api::Gemini] {
            let request = ImagePrompt {
                prompt: "read the sign",
                image: &[0x89, b'P', b'N', b'G', 0, 1, 2],
                mime_type: "image/png",
                model: "m",
                temperature: 0.2,
                max_output_tokens: 512,
            };
            let body = request_body(api, &request);
            let (prompt, image) = prompt_and_image_of_request(api, &body).unwrap();
            assert_eq!(prompt, "read the sign");
            assert_eq!(image, request.image);
            let answer = response_body(api, "m", "{'T': {}}");
            assert_eq!(
                completion_from_body(api, &answer).unwrap().text,
                "{'T': {}}"
            );
        }
    }

    #[test]
    fn urls_follow_each_api_layout() {
        assert_eq!(
            Api::Openai.request_url("http://127.0.0.1:8000/v1/", "x"),
            "http://127.0.0.1:8000/v1/chat/completions"
        );
        assert_eq!(
            Api::Gemini.request_url("http://127.0.0.1:9", "gemini-2.0-flash"),
            "http://127.0.0.1:9/v1beta/models/gemini-2.0-flash:generateContent"
        );
    }

    #[test]
    fn error_and_empty_bodies_are_errors() {
        assert!(completion_from_body(Api::Openai, &error_body(429, "slow down")).is_err());
        assert!(completion_from_body(Api::Gemini, &json!({"candidates": []})).is_err());
        assert!(completion_from_body(Api::Openai, &json!({"choices": [{"message": {}}]})).is_err());
    }
}
