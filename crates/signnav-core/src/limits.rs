//! Every number that comes from outside (flags, TOML settings, recordings, server
//! headers) is checked here before it becomes a duration, a count or a buffer size, with
//! the setting named in the error. `Duration::from_secs_f64` panics on a negative, NaN or
//! huge value; these never do.

use std::time::Duration;

/// Most episodes one `bench` run takes (each keeps a report in memory).
pub const MAX_BENCH_EPISODES: usize = 100_000;
/// Most frames one `trigger-bench` renders (each is kept to be replayed).
pub const MAX_TRIGGER_FRAMES: usize = 10_000;
/// Largest VLM response body read (a real answer is a few kilobytes).
pub const MAX_VLM_RESPONSE_BYTES: usize = 8 * 1024 * 1024;
/// Largest image `parse` uploads (a sign crop is well under a megabyte).
pub const MAX_UPLOAD_BYTES: u64 = 20 * 1024 * 1024;
/// Longest wait a server may ask for with `Retry-After`.
pub const MAX_SERVER_WAIT_S: f64 = 86_400.0;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{setting} must be {rule}, got {value}")]
pub struct LimitError {
    pub setting: String,
    pub rule: String,
    pub value: String,
}

/// `value_s` seconds as a duration, if it is finite and within `min_s..=max_s`.
pub fn seconds(
    setting: &str,
    value_s: f64,
    min_s: f64,
    max_s: f64,
) -> Result<Duration, LimitError> {
    if value_s.is_finite() && (min_s..=max_s).contains(&value_s) {
        Ok(Duration::from_secs_f64(value_s))
    } else {
        Err(LimitError {
            setting: setting.to_string(),
            rule: format!("a number of seconds from {min_s} to {max_s}"),
            value: value_s.to_string(),
        })
    }
}

/// A duration from a peer's number (a server header): clamped into `0..=max_s`, NaN as 0.
pub fn clamped_seconds(value_s: f64, max_s: f64) -> Duration {
    if value_s.is_nan() {
        return Duration::ZERO;
    }
    Duration::from_secs_f64(value_s.clamp(0.0, max_s.max(0.0)))
}

/// A count, if it is at least `min` and at most `max`.
pub fn count(setting: &str, value: usize, min: usize, max: usize) -> Result<usize, LimitError> {
    if (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(LimitError {
            setting: setting.to_string(),
            rule: format!("from {min} to {max}"),
            value: value.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Whatever a user or a server gives, no conversion panics.
        #[test]
        fn conversions_never_panic(v in proptest::num::f64::ANY, n in any::<usize>()) {
            let _ = seconds("x", v, 0.0, 3600.0);
            let d = clamped_seconds(v, MAX_SERVER_WAIT_S);
            prop_assert!(d.as_secs_f64() <= MAX_SERVER_WAIT_S);
            let _ = count("n", n, 1, MAX_BENCH_EPISODES);
        }
    }

    #[test]
    fn errors_name_the_setting_and_the_rule() {
        let e = seconds("--timeout-s", -1.0, 0.1, 3600.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--timeout-s must be a number of seconds from 0.1 to 3600, got -1"
        );
        assert!(seconds("t", 1e300, 0.0, 10.0).is_err());
        assert!(seconds("t", f64::NAN, 0.0, 10.0).is_err());
        assert_eq!(
            seconds("t", 2.5, 0.0, 10.0),
            Ok(Duration::from_millis(2500))
        );
        assert_eq!(clamped_seconds(f64::INFINITY, 5.0), Duration::from_secs(5));
        assert!(count("--episodes", 0, 1, 10)
            .unwrap_err()
            .to_string()
            .contains("--episodes"));
    }
}
