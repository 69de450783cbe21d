//! A circuit breaker, so a dead endpoint costs one timeout and not one per sign: after
//! `threshold` consecutive endpoint failures it opens for `cooldown`, rejecting calls at
//! once; then it lets one trial call through (half-open), which closes it on success or
//! re-opens it on failure. Time is passed in, so tests need no sleeping.

use std::time::{Duration, Instant};

#[derive(Clone, Debug)]
pub(crate) struct CircuitBreaker {
    threshold: u32,
    cooldown: Duration,
    consecutive_failures: u32,
    open_until: Option<Instant>,
}

impl CircuitBreaker {
    pub(crate) fn new(threshold: u32, cooldown: Duration) -> Self {
        CircuitBreaker {
            threshold: threshold.max(1),
            cooldown,
            consecutive_failures: 0,
            open_until: None,
        }
    }

    /// `Err(time left)` while open; `Ok` when closed or when the cool-down is over (the
    /// call is the half-open trial).
    pub(crate) fn check(&mut self, now: Instant) -> Result<(), Duration> {
        match self.open_until {
            Some(until) if now < until => Err(until - now),
            Some(_) => {
                // Half-open: one more failure re-opens it.
                self.open_until = None;
                self.consecutive_failures = self.threshold - 1;
                Ok(())
            }
            None => Ok(()),
        }
    }

    pub(crate) fn record_success(&mut self) {
        self.consecutive_failures = 0;
        self.open_until = None;
    }

    pub(crate) fn record_failure(&mut self, now: Instant) {
        self.consecutive_failures += 1;
        if self.consecutive_failures >= self.threshold {
            self.open_until = Some(now + self.cooldown);
        }
    }

    pub(crate) fn consecutive_failures(&self) -> u32 {
        self.consecutive_failures
    }

    #[cfg(test)]
    fn is_open(&self, now: Instant) -> bool {
        self.open_until.is_some_and(|until| now < until)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opens_after_the_threshold_and_half_opens_after_the_cooldown() {
        let t0 = Instant::now();
        let mut b = CircuitBreaker::new(3, Duration::from_secs(30));
        for _ in 0..2 {
            b.record_failure(t0);
            assert!(b.check(t0).is_ok());
        }
        b.record_failure(t0);
        let left = b.check(t0 + Duration::from_secs(10)).unwrap_err();
        assert_eq!(left, Duration::from_secs(20));
        // Trial call allowed after the cool-down; its failure re-opens at once.
        assert!(b.check(t0 + Duration::from_secs(31)).is_ok());
        b.record_failure(t0 + Duration::from_secs(31));
        assert!(b.is_open(t0 + Duration::from_secs(32)));
        assert!(b.check(t0 + Duration::from_secs(62)).is_ok());
        b.record_success();
        assert_eq!(b.consecutive_failures(), 0);
        assert!(b.check(t0 + Duration::from_secs(62)).is_ok());
    }
}
