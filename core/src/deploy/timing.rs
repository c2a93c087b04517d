//! Tick timing of the control loop: how long each tick's work took, how late ticks started,
//! and how many missed their deadline.

use serde::Serialize;
use std::time::Duration;

/// Collected tick durations.
#[derive(Debug, Clone, Default)]
pub struct TickTimer {
    work_us: Vec<f32>,
    lateness_us: Vec<f32>,
    overruns: u64,
}

/// The summary of a run's ticks (microseconds).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TickStats {
    /// Ticks run.
    pub ticks: u64,
    /// Median work per tick (read state, observe, act, send).
    pub work_p50_us: f32,
    /// 99th percentile of the work.
    pub work_p99_us: f32,
    /// Longest work.
    pub work_max_us: f32,
    /// 99th percentile of how late a tick started after its deadline.
    pub start_late_p99_us: f32,
    /// Ticks whose work did not end before the next deadline.
    pub overruns: u64,
}

fn percentile(sorted: &[f32], p: f32) -> f32 {
    if sorted.is_empty() {
        return 0.0;
    }
    let k = ((sorted.len() - 1) as f32 * p).round() as usize;
    sorted[k.min(sorted.len() - 1)]
}

impl TickTimer {
    /// Records one tick that started `late` after its deadline and worked for `work`, with
    /// `period` between deadlines.
    pub fn record(&mut self, late: Duration, work: Duration, period: Duration) {
        self.work_us.push(work.as_nanos() as f32 / 1e3);
        self.lateness_us.push(late.as_nanos() as f32 / 1e3);
        if late + work > period {
            self.overruns += 1;
        }
    }

    /// The summary so far.
    pub fn stats(&self) -> TickStats {
        let mut work = self.work_us.clone();
        work.sort_by(f32::total_cmp);
        let mut late = self.lateness_us.clone();
        late.sort_by(f32::total_cmp);
        TickStats {
            ticks: work.len() as u64,
            work_p50_us: percentile(&work, 0.5),
            work_p99_us: percentile(&work, 0.99),
            work_max_us: work.last().copied().unwrap_or(0.0),
            start_late_p99_us: percentile(&late, 0.99),
            overruns: self.overruns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_and_overruns_are_counted() {
        let mut t = TickTimer::default();
        let period = Duration::from_millis(20);
        for k in 1..=100u64 {
            t.record(Duration::ZERO, Duration::from_micros(k * 10), period);
        }
        t.record(Duration::from_millis(15), Duration::from_millis(6), period);
        let s = t.stats();
        assert_eq!(s.ticks, 101);
        assert_eq!(s.overruns, 1);
        assert_eq!(s.work_p50_us, 510.0);
        assert_eq!(s.work_max_us, 6000.0);
        assert_eq!(s.start_late_p99_us, 0.0);
    }
}
