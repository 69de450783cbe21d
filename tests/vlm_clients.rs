//! The VLM clients against real HTTP servers on 127.0.0.1: the replay server for both wire
//! formats, and scripted servers that rate-limit, fail, stall, truncate or talk garbage.
//! Every server here answers a bounded number of requests and every wait is bounded.

use axum::body::Bytes;
use axum::extract::State;
use axum::http::{HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};
use axum::routing::post;
use signnav::cue::{Direction, Label};
use signnav::perception::vlm::replay_server::{router, AnswerBook, ReplayState};
use signnav::perception::vlm::wire::{response_body, Api};
use signnav::perception::vlm::{VlmConfig, VlmError, VlmReader};
use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

const IMAGE: &[u8] = b"\x89PNG\r\n\x1a\n not really an image, but bytes to hash";

/// Runs an axum router on 127.0.0.1 in a background thread for the rest of the test.
fn spawn_router(app: axum::Router) -> SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind loopback");
    let address = listener.local_addr().expect("address");
    listener.set_nonblocking(true).expect("nonblocking");
    std::thread::spawn(move || {
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .expect("runtime");
        runtime.block_on(async move {
            let listener = tokio::net::TcpListener::from_std(listener).expect("listener");
            let _ = axum::serve(listener, app).await;
        });
    });
    address
}

fn config(api: Api, address: SocketAddr) -> VlmConfig {
    VlmConfig {
        api,
        endpoint: Some(match api {
            Api::Openai => format!("http://{address}/v1"),
            Api::Gemini => format!("http://{address}"),
        }),
        model: "test-model".into(),
        samples: 1,
        timeout_s: 2.0,
        max_retries: 3,
        backoff_initial_s: 0.05,
        backoff_max_s: 3.0,
        ..VlmConfig::default()
    }
}

fn replay_with(answers: Vec<(&str, Vec<&str>)>) -> (SocketAddr, Arc<ReplayState>) {
    let mut book = AnswerBook::default();
    for (key, list) in answers {
        book.by_key.insert(
            key.to_string(),
            list.into_iter().map(str::to_string).collect(),
        );
    }
    let state = ReplayState::new(book);
    (spawn_router(router(Arc::clone(&state))), state)
}

#[test]
fn both_apis_read_a_sign_from_the_replay_server_by_image_hash_and_by_sign_key() {
    let hash = signnav::perception::vlm::image_sha256(IMAGE);
    let (address, state) = replay_with(vec![
        (
            hash.as_str(),
            vec!["{'S': {'TOILET': 'LEFT'}, 'T': {'TOWER B': 'RIGHT'}}"],
        ),
        (
            "IMG_1_0",
            vec!["```json\n{\"text\": {\"EXIT\": \"back\"}}\n```"],
        ),
    ]);
    for api in [Api::Openai, Api::Gemini] {
        let mut reader = VlmReader::new(config(api, address)).unwrap();
        let reading = reader.read("read it", IMAGE, "image/png", None).unwrap();
        let cues: Vec<_> = reading
            .cues
            .iter()
            .map(|v| (v.cue.place.as_str(), v.cue.label, v.cue.dir.0.clone()))
            .collect();
        assert_eq!(
            cues,
            vec![
                ("TOILET", Label::Symbol, vec![Direction::Left]),
                ("TOWER B", Label::Text, vec![Direction::Right]),
            ],
            "{api:?}"
        );
        let by_key = reader
            .read("read it", b"other image", "image/png", Some("IMG_1_0"))
            .unwrap();
        assert_eq!(by_key.cues[0].cue.place, "EXIT");
        let usage = reader.usage().snapshot();
        assert_eq!((usage.requests, usage.failed_requests), (2, 0));
        assert!(usage.completion_tokens > 0 && usage.latency_ms_median.is_some());
    }
    assert_eq!(state.served(), 4);
    // No answer recorded: a 404, reported, not retried, and not held against the endpoint.
    let mut reader = VlmReader::new(config(Api::Openai, address)).unwrap();
    let err = reader.read("p", b"unknown", "image/png", None).unwrap_err();
    assert!(
        matches!(
            err,
            VlmError::Status {
                status: 404,
                attempts: 1,
                ..
            }
        ),
        "{err}"
    );
    assert!(!err.is_endpoint_failure());
}

#[test]
fn votes_over_samples_and_caches_repeated_frames() {
    let (address, state) = replay_with(vec![(
        "sign-7",
        vec![
            "{'T': {'RADIOLOGY': 'LEFT', 'CAFE': 'RIGHT'}}",
            "{'T': {'RADIOLOGY': 'LEFT'}}",
            "{'T': {'RADIOLOGY': 'STRAIGHT', 'CAFE': 'RIGHT'}}",
            "{'T': {'RADIOLOGY': 'LEFT', 'CAFE': 'RIGHT'}}",
            "I am not sure what this sign says.",
        ],
    )]);
    let mut reader = VlmReader::new(VlmConfig {
        samples: 5,
        ..config(Api::Gemini, address)
    })
    .unwrap();
    let reading = reader
        .read("p", IMAGE, "image/png", Some("sign-7"))
        .unwrap();
    assert_eq!(reading.answered, 5);
    assert_eq!(reading.answers.len(), 5);
    let radiology = &reading.cues[0];
    assert_eq!(radiology.cue.place, "RADIOLOGY");
    assert_eq!(radiology.cue.dir.0, vec![Direction::Left]);
    // 3 of the 4 readable answers say LEFT.
    assert!((radiology.confidence - 0.75).abs() < 1e-12, "{radiology:?}");
    assert_eq!(reading.cues[1].cue.place, "CAFE");
    assert!(
        reading.errors.iter().any(|e| e.contains("sample 5")),
        "{:?}",
        reading.errors
    );
    assert_eq!(state.served(), 5);
    let again = reader
        .read("p", IMAGE, "image/png", Some("sign-7"))
        .unwrap();
    assert_eq!(again, reading);
    assert_eq!(
        state.served(),
        5,
        "a cached frame must not reach the server"
    );
    // Another prompt is another question.
    reader
        .read("p2", IMAGE, "image/png", Some("sign-7"))
        .unwrap();
    assert_eq!(state.served(), 10);
    let usage = reader.usage().snapshot();
    assert_eq!((usage.signs, usage.cache_hits, usage.requests), (3, 1, 10));
}

/// A server that plays a script of responses, one per request, and counts requests and
/// the most that were in flight at once.
#[derive(Default)]
struct Script {
    steps: Mutex<VecDeque<Step>>,
    requests: AtomicUsize,
    in_flight: AtomicUsize,
    max_in_flight: AtomicUsize,
}

#[derive(Clone)]
struct Step {
    status: u16,
    retry_after: Option<&'static str>,
    body: String,
    delay: Duration,
}

fn ok_step(text: &str) -> Step {
    Step {
        status: 200,
        retry_after: None,
        body: response_body(Api::Openai, "m", text).to_string(),
        delay: Duration::ZERO,
    }
}

fn status_step(status: u16, retry_after: Option<&'static str>) -> Step {
    Step {
        status,
        retry_after,
        body: r#"{"error": {"message": "scripted failure"}}"#.into(),
        delay: Duration::ZERO,
    }
}

async fn scripted(State(script): State<Arc<Script>>, _h: HeaderMap, _b: Bytes) -> Response {
    script.requests.fetch_add(1, Ordering::SeqCst);
    let now = script.in_flight.fetch_add(1, Ordering::SeqCst) + 1;
    script.max_in_flight.fetch_max(now, Ordering::SeqCst);
    let step = script
        .steps
        .lock()
        .unwrap()
        .pop_front()
        .unwrap_or_else(|| status_step(500, None));
    tokio::time::sleep(step.delay).await;
    script.in_flight.fetch_sub(1, Ordering::SeqCst);
    let mut response = (
        StatusCode::from_u16(step.status).unwrap(),
        [("content-type", "application/json")],
        step.body,
    )
        .into_response();
    if let Some(after) = step.retry_after {
        response
            .headers_mut()
            .insert("retry-after", HeaderValue::from_static(after));
    }
    response
}

fn spawn_script(steps: Vec<Step>) -> (SocketAddr, Arc<Script>) {
    let script = Arc::new(Script {
        steps: Mutex::new(steps.into()),
        ..Script::default()
    });
    let app = axum::Router::new()
        .route("/v1/chat/completions", post(scripted))
        .with_state(Arc::clone(&script));
    (spawn_router(app), script)
}

#[test]
fn rate_limits_are_retried_after_the_time_the_server_asks() {
    let (address, script) = spawn_script(vec![
        status_step(429, Some("1")),
        ok_step("{'T': {'EXIT': 'LEFT'}}"),
    ]);
    let mut reader = VlmReader::new(config(Api::Openai, address)).unwrap();
    let started = Instant::now();
    let reading = reader.read("p", IMAGE, "image/png", None).unwrap();
    let waited = started.elapsed();
    assert_eq!(reading.cues[0].cue.place, "EXIT");
    assert_eq!(script.requests.load(Ordering::SeqCst), 2);
    assert!(
        waited >= Duration::from_millis(950),
        "retried after {waited:?}, not after Retry-After: 1"
    );
    assert_eq!(reader.usage().snapshot().attempts, 2);

    // A Retry-After longer than we are willing to wait gives up at once.
    let (address, script) = spawn_script(vec![status_step(429, Some("120"))]);
    let mut reader = VlmReader::new(config(Api::Openai, address)).unwrap();
    let err = reader.read("p", IMAGE, "image/png", None).unwrap_err();
    assert!(matches!(err, VlmError::RetryAfterTooLong { .. }), "{err}");
    assert_eq!(script.requests.load(Ordering::SeqCst), 1);
}

#[test]
fn server_errors_are_retried_with_backoff_and_then_reported() {
    let (address, script) = spawn_script(vec![
        status_step(500, None),
        status_step(503, None),
        ok_step("{'T': {'LIFT': 'STRAIGHT'}}"),
    ]);
    let mut reader = VlmReader::new(config(Api::Openai, address)).unwrap();
    let reading = reader.read("p", IMAGE, "image/png", None).unwrap();
    assert_eq!(reading.cues[0].cue.place, "LIFT");
    assert_eq!(script.requests.load(Ordering::SeqCst), 3);

    // Only 500s: 1 + max_retries attempts, then the status and its message.
    let (address, script) = spawn_script(vec![]);
    let mut reader = VlmReader::new(VlmConfig {
        max_retries: 2,
        ..config(Api::Openai, address)
    })
    .unwrap();
    let err = reader.read("p", IMAGE, "image/png", None).unwrap_err();
    assert!(
        matches!(&err, VlmError::Status { status: 500, attempts: 3, message, .. } if message == "scripted failure"),
        "{err}"
    );
    assert_eq!(script.requests.load(Ordering::SeqCst), 3);

    // A client error is not retried.
    let (address, script) = spawn_script(vec![status_step(400, None)]);
    let mut reader = VlmReader::new(config(Api::Openai, address)).unwrap();
    assert!(reader.read("p", IMAGE, "image/png", None).is_err());
    assert_eq!(script.requests.load(Ordering::SeqCst), 1);
}

#[test]
fn slow_answers_time_out_per_request() {
    let slow = Step {
        delay: Duration::from_secs(5),
        ..ok_step("{'T': {'A': 'LEFT'}}")
    };
    let (address, script) = spawn_script(vec![slow.clone(), slow]);
    let mut reader = VlmReader::new(VlmConfig {
        timeout_s: 0.3,
        max_retries: 1,
        ..config(Api::Openai, address)
    })
    .unwrap();
    let started = Instant::now();
    let err = reader.read("p", IMAGE, "image/png", None).unwrap_err();
    assert!(
        matches!(err, VlmError::Timeout { attempts: 2, .. }),
        "{err}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(3),
        "{:?}",
        started.elapsed()
    );
    assert_eq!(script.requests.load(Ordering::SeqCst), 2);
}

#[test]
fn concurrent_samples_stay_within_the_bound() {
    let step = Step {
        delay: Duration::from_millis(150),
        ..ok_step("{'T': {'A': 'LEFT'}}")
    };
    let (address, script) = spawn_script(vec![step; 6]);
    let mut reader = VlmReader::new(VlmConfig {
        samples: 6,
        max_concurrent: 2,
        ..config(Api::Openai, address)
    })
    .unwrap();
    let reading = reader.read("p", IMAGE, "image/png", None).unwrap();
    assert_eq!(reading.answered, 6);
    assert_eq!(script.max_in_flight.load(Ordering::SeqCst), 2);
}

/// A raw TCP server for what HTTP frameworks will not do: answer with `reply` (or never)
/// to each of at most `connections` connections.
fn raw_server(reply: Option<&'static [u8]>, connections: usize) -> SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address");
    std::thread::spawn(move || {
        let mut held = Vec::new();
        for stream in listener.incoming().take(connections) {
            let Ok(mut stream) = stream else { continue };
            let _ = stream.set_read_timeout(Some(Duration::from_millis(500)));
            let mut buf = [0u8; 65536];
            let _ = stream.read(&mut buf);
            match reply {
                Some(bytes) => {
                    let _ = stream.write_all(bytes);
                    let _ = stream.flush();
                }
                // Never answer: keep the connection open until the thread ends.
                None => held.push(stream),
            }
        }
        std::thread::sleep(Duration::from_secs(10));
    });
    address
}

#[test]
fn truncated_bodies_garbage_and_silent_servers_are_errors_with_reasons() {
    let truncated: &'static [u8] = b"HTTP/1.1 200 OK\r\ncontent-type: application/json\r\ncontent-length: 500\r\nconnection: close\r\n\r\n{\"choices\": [{\"mess";
    let garbage: &'static [u8] = b"HTTP/1.1 200 OK\r\ncontent-type: application/json\r\ncontent-length: 15\r\nconnection: close\r\n\r\n<html>oops</htm";
    for (reply, what) in [
        (Some(truncated), "truncated"),
        (Some(garbage), "garbage"),
        (None, "silent"),
    ] {
        let address = raw_server(reply, 3);
        let mut reader = VlmReader::new(VlmConfig {
            timeout_s: 0.4,
            max_retries: 2,
            ..config(Api::Openai, address)
        })
        .unwrap();
        let started = Instant::now();
        let err = reader.read("p", IMAGE, "image/png", None).unwrap_err();
        assert!(
            started.elapsed() < Duration::from_secs(5),
            "{what}: {:?}",
            started.elapsed()
        );
        assert!(err.is_endpoint_failure(), "{what}: {err}");
        match what {
            "silent" => assert!(
                matches!(err, VlmError::Timeout { attempts: 3, .. }),
                "{err}"
            ),
            "garbage" => assert!(err.to_string().contains("not JSON"), "{err}"),
            _ => assert!(
                matches!(err, VlmError::BadResponse { attempts: 3, .. }),
                "{err}"
            ),
        }
    }
}

#[test]
fn a_dead_endpoint_opens_the_breaker_so_later_signs_fail_fast() {
    let address = {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        l.local_addr().unwrap()
    };
    let mut reader = VlmReader::new(VlmConfig {
        max_retries: 1,
        breaker_failures: 2,
        breaker_cooldown_s: 60.0,
        ..config(Api::Openai, address)
    })
    .unwrap();
    for i in 0..2u8 {
        let err = reader.read("p", &[i], "image/png", None).unwrap_err();
        assert!(matches!(err, VlmError::Connect { .. }), "{err}");
    }
    let started = Instant::now();
    let err = reader.read("p", b"third", "image/png", None).unwrap_err();
    assert!(
        matches!(err, VlmError::CircuitOpen { failures: 2, .. }),
        "{err}"
    );
    assert!(started.elapsed() < Duration::from_millis(50));
    assert_eq!(reader.usage().snapshot().circuit_open_skips, 1);
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn mission(args: &[&str]) -> serde_json::Value {
    let report = tempfile::NamedTempFile::new().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["mission", "-q", "--report"])
        .arg(report.path())
        .args(args)
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(report.path()).unwrap()).unwrap()
}

#[test]
fn missions_parse_signs_through_a_replay_server_in_another_process() {
    let mut server = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args([
            "vlm-replay",
            "-q",
            "--port",
            "0",
            "--map",
            "maps/hospital.geojson",
            "--answers",
        ])
        .arg(Path::new(
            "fixtures/sign-understanding/gemini-2.0-flash_recognition.json",
        ))
        .current_dir(root())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    {
        use std::io::BufRead;
        let stdout = server.stdout.take().unwrap();
        std::io::BufReader::new(stdout)
            .read_line(&mut line)
            .unwrap();
    }
    let url = line.trim().to_string();
    assert!(url.starts_with("http://127.0.0.1:"), "{url:?}");
    for api in ["openai", "gemini"] {
        let endpoint = if api == "openai" {
            format!("{url}/v1")
        } else {
            url.clone()
        };
        let report = mission(&[
            "--perception",
            "vlm",
            "--vlm",
            api,
            "--endpoint",
            &endpoint,
            "--samples",
            "3",
        ]);
        assert_eq!(report["success"], true, "{api}: {report}");
        assert!(report["signs_read"].as_u64().unwrap() >= 1);
        let vlm = &report["vlm"];
        assert_eq!(vlm["failed_requests"], 0, "{vlm}");
        assert_eq!(
            vlm["requests"].as_u64(),
            Some(3 * (vlm["signs"].as_u64().unwrap() - vlm["cache_hits"].as_u64().unwrap()))
        );
    }
    let _ = server.kill();
    let _ = server.wait();
}

#[test]
fn the_mission_goes_on_when_the_vlm_is_down() {
    let dead = {
        let l = TcpListener::bind("127.0.0.1:0").unwrap();
        format!("http://{}/v1", l.local_addr().unwrap())
    };
    let report = mission(&[
        "--perception",
        "vlm",
        "--endpoint",
        &dead,
        "--timeout-s",
        "0.5",
        // Every board tried, so the breaker opens and later boards are skipped (a robot
        // sure of its pose would pass them by before the breaker mattered).
        "--read-every-board",
    ]);
    assert_eq!(report["success"], true, "{report}");
    assert_eq!(report["signs_read"], 0);
    assert!(
        report["vlm"]["circuit_open_skips"].as_u64().unwrap() >= 1,
        "{}",
        report["vlm"]
    );
    let events = report["events"].as_array().unwrap();
    let failures: Vec<&str> = events
        .iter()
        .filter(|e| e["kind"] == "parse_failed")
        .filter_map(|e| e["detail"].as_str())
        .collect();
    assert!(failures.len() >= 2, "{failures:?}");
    // A dead endpoint is an outage: the first board waits it out with back-off (180 s of
    // mission time, then given up), later boards try once each and do not wait again.
    assert!(
        failures[0].contains("the sign reader has not answered for 18"),
        "{failures:?}"
    );
    assert!(
        failures[1..]
            .iter()
            .all(|f| f.contains("not waiting again")),
        "{failures:?}"
    );
    let waited_s = report["outage_wait_s"].as_f64().unwrap();
    assert!((175.0..=200.0).contains(&waited_s), "waited {waited_s} s");
    assert!(events
        .iter()
        .any(|e| e["kind"] == "outage" && e["detail"].as_str().unwrap().contains("asking again")));
}

#[test]
fn parse_prints_the_voted_reading_of_an_image_file() {
    let plan = signnav::floorplan::FloorPlan::load(&root().join("maps/hospital.geojson")).unwrap();
    let sign = &plan.signs[0];
    let dir = tempfile::tempdir().unwrap();
    let image_path = dir.path().join("board.png");
    signnav::board_drawing::render_board(sign, 640)
        .save(&image_path)
        .unwrap();
    let hash = signnav::perception::vlm::image_sha256(&std::fs::read(&image_path).unwrap());
    let answer = signnav::perception::vlm::replay_server::released_style_answer(&sign.cues);
    let (address, _state) = replay_with(vec![(hash.as_str(), vec![answer.as_str()])]);
    let saved = dir.path().join("answers");
    let out = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args([
            "parse",
            "--vlm",
            "gemini",
            "--samples",
            "2",
            "--map",
            "maps/hospital.geojson",
        ])
        .arg("--endpoint")
        .arg(format!("http://{address}"))
        .arg("--save-answers")
        .arg(&saved)
        .arg(&image_path)
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cues = printed["reading"]["cues"].as_array().unwrap();
    assert_eq!(cues.len(), sign.cues.len(), "{printed}");
    assert!(cues.iter().all(|c| c["confidence"] == 1.0));
    assert_eq!(printed["usage"]["requests"], 2);
    // What it saved is what vlm-replay serves.
    let book = AnswerBook::load(&saved).unwrap();
    assert_eq!(book.by_key[&hash], vec![answer.clone(), answer]);

    // Not an image: exit 2 with the reason.
    let out = Command::new(env!("CARGO_BIN_EXE_signnav"))
        .args(["parse", "--endpoint", "http://127.0.0.1:9/v1", "Cargo.toml"])
        .current_dir(root())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("neither a PNG nor a JPEG"));
}

#[test]
fn vlm_detection_reads_boxes_from_the_model_answer() {
    use signnav::perception::detect::{SignDetector, VlmDetector, VLM_DETECTION_PROMPT};
    let image = image::RgbImage::from_pixel(640, 480, image::Rgb([200, 200, 200]));
    let png = signnav::board_drawing::png_bytes(&image);
    let hash = signnav::perception::vlm::image_sha256(&png);
    let (address, state) = replay_with(vec![(
        hash.as_str(),
        vec!["```json\n{\"signs\": [{\"box_2d\": [100, 250, 500, 750], \"score\": 0.8}]}\n```"],
    )]);
    let mut detector = VlmDetector {
        reader: VlmReader::new(config(Api::Gemini, address)).unwrap(),
        prompt: VLM_DETECTION_PROMPT.to_string(),
    };
    let boxes = detector.detect(&image).unwrap();
    assert_eq!(boxes.len(), 1);
    assert_eq!(boxes[0].bbox, [160.0, 48.0, 480.0, 240.0]);
    assert_eq!(state.served(), 1);
    // An unknown image gets a 404 from the replay server: an error, not a panic.
    let other = image::RgbImage::new(64, 48);
    assert!(detector.detect(&other).is_err());
}

/// An endless body is refused once it passes the cap, without filling memory; a
/// hostile `Retry-After` is clamped, never a panic.
#[test]
fn endless_bodies_and_hostile_retry_after_headers_end_with_an_error() {
    let listener = TcpListener::bind("127.0.0.1:0").expect("bind");
    let address = listener.local_addr().expect("address");
    std::thread::spawn(move || {
        // One connection, streamed for at most 20 s.
        if let Some(Ok(mut stream)) = listener.incoming().next() {
            let mut buf = [0u8; 65536];
            let _ = stream.set_read_timeout(Some(Duration::from_millis(500)));
            let _ = stream.read(&mut buf);
            let _ = stream.write_all(
                b"HTTP/1.1 200 OK\r\ncontent-type: application/json\r\ntransfer-encoding: chunked\r\n\r\n",
            );
            let chunk = vec![b'['; 65536];
            let started = Instant::now();
            while started.elapsed() < Duration::from_secs(20) {
                let head = format!("{:x}\r\n", chunk.len());
                if stream.write_all(head.as_bytes()).is_err()
                    || stream.write_all(&chunk).is_err()
                    || stream.write_all(b"\r\n").is_err()
                {
                    break;
                }
            }
        }
    });
    let mut reader = VlmReader::new(VlmConfig {
        timeout_s: 30.0,
        max_retries: 0,
        ..config(Api::Openai, address)
    })
    .unwrap();
    let started = Instant::now();
    let err = reader.read("p", IMAGE, "image/png", None).unwrap_err();
    assert!(err.to_string().contains("response body is over"), "{err}");
    assert!(
        started.elapsed() < Duration::from_secs(15),
        "{:?}",
        started.elapsed()
    );

    let hostile: &'static [u8] = b"HTTP/1.1 429 Too Many Requests\r\nretry-after: 1e300\r\ncontent-length: 0\r\nconnection: close\r\n\r\n";
    let address = raw_server(Some(hostile), 3);
    let mut reader = VlmReader::new(VlmConfig {
        max_retries: 2,
        ..config(Api::Openai, address)
    })
    .unwrap();
    let started = Instant::now();
    let err = reader.read("p", IMAGE, "image/png", None).unwrap_err();
    assert!(started.elapsed() < Duration::from_secs(5), "{err}");
}

#[test]
fn settings_that_cannot_be_durations_are_refused_by_name() {
    for (config, name) in [
        (
            VlmConfig {
                timeout_s: 1e300,
                ..VlmConfig::default()
            },
            "timeout_s",
        ),
        (
            VlmConfig {
                backoff_initial_s: f64::INFINITY,
                ..VlmConfig::default()
            },
            "backoff_initial_s",
        ),
        (
            VlmConfig {
                breaker_cooldown_s: 1e20,
                ..VlmConfig::default()
            },
            "breaker_cooldown_s",
        ),
        (
            VlmConfig {
                backoff_max_s: -1.0,
                ..VlmConfig::default()
            },
            "backoff_max_s",
        ),
    ] {
        let err = config.validate().unwrap_err();
        assert!(
            matches!(err, signnav::perception::vlm::VlmConfigError::Invalid(_)),
            "{name}: {err:?}"
        );
        assert!(err.to_string().contains(name), "{name}: {err}");
    }
}

#[test]
fn an_endpoint_outage_is_unavailable_to_the_core_and_ends_when_the_server_is_back() {
    use signnav::perception::vlm::replay_server::{router, PlannedOutage};
    use signnav::sim::perception::{reading_response, ReadError};
    use signnav::world::WorldResponse;
    let hash = signnav::perception::vlm::image_sha256(IMAGE);
    let mut book = AnswerBook::default();
    book.by_key
        .insert(hash, vec!["{'T': {'TOWER B': 'RIGHT'}}".to_string()]);
    let outage = PlannedOutage {
        after_s: 0.0,
        lasting_s: 0.8,
    };
    let state = ReplayState::build(book, None, Some(outage));
    let address = spawn_router(router(Arc::clone(&state)));
    let mut reader = VlmReader::new(VlmConfig {
        max_retries: 0,
        ..config(Api::Openai, address)
    })
    .unwrap();
    let started = Instant::now();
    let down = reader
        .read("read it", IMAGE, "image/png", None)
        .unwrap_err();
    assert!(
        matches!(down, VlmError::Status { status: 503, .. }),
        "{down:?}"
    );
    // What a world tells the core: the reader is out (wait), not that the board is junk.
    match reading_response(Err(ReadError::Vlm(down))) {
        WorldResponse::Unavailable { reason } => assert!(reason.contains("503"), "{reason}"),
        other => panic!("{other:?}"),
    }
    // An unreadable board stays a failed read.
    assert!(matches!(
        reading_response(Err(ReadError::NothingRead)),
        WorldResponse::Reading { result: Err(_) }
    ));
    std::thread::sleep(Duration::from_millis(900).saturating_sub(started.elapsed()));
    let back = reader.read("read it", IMAGE, "image/png", None).unwrap();
    assert_eq!(back.cues[0].cue.place, "TOWER B");
    assert_eq!((state.refused(), state.served()), (1, 1));
}
