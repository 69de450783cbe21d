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
        let Some(now_s) = process_cpu_s() else {
            return;
        };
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
    fn a_tick_that_computes_uses_cpu_and_one_that_sleeps_does_not() {
        let mut cpu = TickCpu::default();
        cpu.end_tick();
        // Busy for about 30 ms of CPU.
        let started = std::time::Instant::now();
        let mut x = 0u64;
        while started.elapsed() < std::time::Duration::from_millis(30) {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
        }
        std::hint::black_box(x);
        cpu.end_tick();
        std::thread::sleep(std::time::Duration::from_millis(50));
        cpu.end_tick();
        let (median, p99, total_s) = cpu.summary();
        assert_eq!(cpu.per_tick_ms.len(), 2);
        let (busy, idle) = (cpu.per_tick_ms[0], cpu.per_tick_ms[1]);
        assert!(busy >= 10.0, "busy tick {busy} ms");
        assert!(idle < busy / 2.0, "sleeping tick {idle} ms, busy {busy} ms");
        assert!(median.is_some() && p99.is_some() && total_s > 0.0);
    }
}
