//! Parse time of VLM answers against their size: well-formed answers padded with prose,
//! and hostile walls of brackets. Parsing is bounded (answers over 64 KiB are refused,
//! at most 16 bracket starts are tried), so time grows at most linearly with size.
//!
//! `cargo bench --bench answer_parse` prints medians; under `cargo test` it runs once per
//! size as a smoke check.

use signnav::perception::vlm::answer::parse_answer;
use std::time::Instant;

fn median_us(text: &str, repeats: usize) -> f64 {
    let mut v: Vec<f64> = (0..repeats)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(parse_answer(std::hint::black_box(text)));
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let benchmarking = std::env::args().any(|a| a == "--bench");
    let repeats = if benchmarking { 21 } else { 1 };
    let answer = r#"{"text": {"TOWER B": "left", "WARDS": ["straight", "right"]}, "symbol": {"toilet": "right"}}"#;
    println!(
        "{:>10} {:>16} {:>16}",
        "bytes", "answer+prose us", "brackets us"
    );
    for size in [1_000usize, 4_000, 16_000, 64_000, 256_000, 1_000_000] {
        let prose = "The sign (blue, [left wall]) reads: ".repeat(size / 36 + 1);
        let padded = format!(
            "{}{answer}",
            &prose[..size.saturating_sub(answer.len()).min(prose.len())]
        );
        let brackets = "[".repeat(size);
        println!(
            "{size:>10} {:>16.1} {:>16.1}",
            median_us(&padded, repeats),
            median_us(&brackets, repeats)
        );
    }
}
