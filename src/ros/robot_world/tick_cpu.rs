//! The mission node's CPU a tick: the process's CPU time (every thread: the mission,
//! the trigger's and reader's models, the DDS event loop) between the ends of two
//! ticks, for the report's real-time budget (`ros mission` prints its median and p99).

/// Ticks whose CPU is kept for the percentiles: an hour at 10 Hz is 36,000; past this
/// the total still counts and the percentiles are of the first ticks.
const MAX_TICKS_KEPT: usize = 1_000_000;

#[derive(Default)]
pub(super) struct TickCpu {
    last_s: Option<f64>,
    per_tick_ms: Vec<f64>,
    total_s: f64,
}

impl TickCpu {
    /// Called at the end of each tick, before the world waits out the tick's time (the
    /// wait costs no CPU, so it falls in neither tick).
    pub(super) fn end_tick(&mut self) {
        if let Some(now_s) = process_cpu_s() {
            self.record(now_s);
        }
    }

    /// The process's CPU clock read at a tick's end.
    fn record(&mut self, now_s: f64) {
        if let Some(last_s) = self.last_s {
            let used_s = (now_s - last_s).max(0.0);
            self.total_s += used_s;
            if self.per_tick_ms.len() < MAX_TICKS_KEPT {
                self.per_tick_ms.push(used_s * 1e3);
            }
        }
        self.last_s = Some(now_s);
    }

    /// Median and 99th percentile CPU ms a tick, and the CPU seconds of every tick.
    pub(super) fn summary(&self) -> (Option<f64>, Option<f64>, f64) {
        let mut v = self.per_tick_ms.clone();
        v.sort_by(f64::total_cmp);
        let round = |x: f64| (x * 100.0).round() / 100.0;
        (
            crate::stats::percentile(&v, 0.5).map(round),
            crate::stats::percentile(&v, 0.99).map(round),
            round(self.total_s),
        )
    }
}

/// CPU seconds this process has used (all its threads), to the nanosecond.
fn process_cpu_s() -> Option<f64> {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec for the duration of the call, and
    // CLOCK_PROCESS_CPUTIME_ID is a clock every Linux kernel has.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    (rc == 0).then_some(t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_tick_counts_the_cpu_since_the_last_one() {
        let mut cpu = TickCpu::default();
        // The first reading starts the count; a clock read back (it cannot be) counts 0.
        for now_s in [10.0, 10.004, 10.010, 10.011, 10.009, 10.039] {
            cpu.record(now_s);
        }
        let ms: Vec<f64> = cpu
            .per_tick_ms
            .iter()
            .map(|m| (m * 1e3).round() / 1e3)
            .collect();
        assert_eq!(ms, vec![4.0, 6.0, 1.0, 0.0, 30.0]);
        let (median, p99, total_s) = cpu.summary();
        assert_eq!(median, Some(4.0));
        assert!(p99.is_some_and(|p| p > 6.0 && p <= 30.0), "{p99:?}");
        assert!((total_s - 0.04).abs() < 1e-9, "{total_s}");
    }

    /// The process clock counts this thread's work (other tests' threads only add to it).
    #[test]
    fn the_process_clock_counts_work_done() {
        let before = process_cpu_s().unwrap();
        // A fixed amount of work (tens of ms on any machine), however the thread is
        // scheduled: a loop timed by the wall clock gets less CPU on a busy machine.
        let mut x = 0u64;
        for i in 0..50_000_000u64 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(i));
        }
        std::hint::black_box(x);
        let used_ms = (process_cpu_s().unwrap() - before) * 1e3;
        assert!(used_ms >= 5.0, "50 million steps counted as {used_ms} ms");
    }
}
