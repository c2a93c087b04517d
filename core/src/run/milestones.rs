//! Training milestones read from a run's `train.jsonl`: the env steps and minutes it took to
//! its first success and to given success rates (the table the sit_down experiments report).
//!
//! A rate counts as reached at the first iteration where the default-start episodes of a
//! trailing window (the fewest most recent iterations that hold at least `window_episodes` of
//! them) succeed at that rate or more, so one lucky iteration of a dozen episodes does not count.
//! Minutes are the sum of each iteration's own wall time (its env steps over its env steps per
//! second): the time spent between iterations (checkpoint writes) is not in them.

use serde_json::Value;
use std::collections::VecDeque;

/// The success rates `physhsi curves` reports milestones for (issue 7's table: 10 / 25 / 50 %).
pub const DEFAULT_RATES: [f64; 3] = [0.10, 0.25, 0.50];

/// When a run first reached something.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reached {
    /// Iteration index (from the log).
    pub iteration: u64,
    /// Env steps taken up to and including that iteration.
    pub env_steps: u64,
    /// Training minutes up to and including that iteration.
    pub minutes: f64,
}

/// One milestone and, if the run got there, when.
#[derive(Debug, Clone, PartialEq)]
pub struct Milestone {
    /// What it is ("first success", "10 % success").
    pub label: String,
    /// When it was reached; `None` if never.
    pub reached: Option<Reached>,
}

/// The milestones of one run and its extent.
#[derive(Debug, Clone, PartialEq)]
pub struct MilestoneReport {
    /// Iterations logged.
    pub iterations: usize,
    /// Env steps at the last logged iteration.
    pub env_steps: u64,
    /// Training minutes in all.
    pub minutes: f64,
    /// The best trailing-window success rate, `None` before any window was complete.
    pub best_window_rate: Option<f64>,
    /// The trailing-window success rate at the last iteration.
    pub final_window_rate: Option<f64>,
    /// First success, then one per rate threshold.
    pub milestones: Vec<Milestone>,
}

/// One log row's numbers this module reads.
struct Row {
    iteration: u64,
    env_steps: u64,
    minutes: f64,
    episodes: u64,
    successes: u64,
}

fn field(row: &Value, key: &str) -> Option<f64> {
    row.get(key)?.as_f64().filter(|v| v.is_finite())
}

/// The rows with their running minutes; a row without `iteration` or `env_steps` is an error
/// that names its line.
fn parse(rows: &[Value]) -> anyhow::Result<Vec<Row>> {
    let mut minutes = 0.0;
    let mut prev_steps = 0.0;
    rows.iter()
        .enumerate()
        .map(|(i, r)| {
            let (Some(iteration), Some(env_steps)) = (field(r, "iteration"), field(r, "env_steps")) else {
                anyhow::bail!("train.jsonl line {}: `iteration` and `env_steps` must be numbers", i + 1);
            };
            if let Some(rate) = field(r, "env_steps_per_s").filter(|v| *v > 0.0) {
                minutes += (env_steps - prev_steps).max(0.0) / rate / 60.0;
            }
            prev_steps = env_steps;
            let episodes = field(r, "success_episodes").unwrap_or(0.0);
            let rate = field(r, "success_rate").unwrap_or(0.0);
            Ok(Row {
                iteration: iteration as u64,
                env_steps: env_steps as u64,
                minutes,
                episodes: episodes as u64,
                successes: (rate * episodes).round() as u64,
            })
        })
        .collect()
}

/// The milestones of a run whose log rows are `rows`: first success and each of `thresholds`
/// (fractions) over trailing windows of at least `window_episodes` default-start episodes.
pub fn milestones(
    rows: &[Value],
    thresholds: &[f64],
    window_episodes: u64,
) -> anyhow::Result<MilestoneReport> {
    let rows = parse(rows)?;
    let reached = |r: &Row| Reached { iteration: r.iteration, env_steps: r.env_steps, minutes: r.minutes };
    let mut first_success = None;
    let mut at_threshold: Vec<Option<Reached>> = vec![None; thresholds.len()];
    let (mut best, mut last) = (None::<f64>, None::<f64>);
    let mut window: VecDeque<(u64, u64)> = VecDeque::new();
    let (mut episodes, mut successes) = (0u64, 0u64);
    for r in &rows {
        if r.successes > 0 && first_success.is_none() {
            first_success = Some(reached(r));
        }
        window.push_back((r.episodes, r.successes));
        episodes += r.episodes;
        successes += r.successes;
        // Drop the oldest iterations while the rest still hold a full window.
        while let Some(&(e, s)) = window.front() {
            if episodes - e < window_episodes {
                break;
            }
            window.pop_front();
            episodes -= e;
            successes -= s;
        }
        if episodes < window_episodes || episodes == 0 {
            continue;
        }
        let rate = successes as f64 / episodes as f64;
        last = Some(rate);
        best = Some(best.map_or(rate, |b: f64| b.max(rate)));
        for (slot, &t) in at_threshold.iter_mut().zip(thresholds) {
            if slot.is_none() && rate >= t {
                *slot = Some(reached(r));
            }
        }
    }
    let mut list = vec![Milestone { label: "first success".into(), reached: first_success }];
    list.extend(
        thresholds
            .iter()
            .zip(at_threshold)
            .map(|(t, reached)| Milestone { label: format!("{:.0} % success", t * 100.0), reached }),
    );
    let end = rows.last();
    Ok(MilestoneReport {
        iterations: rows.len(),
        env_steps: end.map_or(0, |r| r.env_steps),
        minutes: end.map_or(0.0, |r| r.minutes),
        best_window_rate: best,
        final_window_rate: last,
        milestones: list,
    })
}

impl MilestoneReport {
    /// A Markdown table of the milestones and a line on the run's extent and rates.
    pub fn markdown(&self, window_episodes: u64) -> String {
        let pct = |r: Option<f64>| r.map_or("–".to_string(), |r| format!("{:.1} %", r * 100.0));
        let mut s = format!(
            "{} iterations, {:.2} M env steps, {:.1} training minutes; success over the last {} \
             default-start episodes: best {}, final {}\n\n| milestone | iteration | env steps | minutes |\n|---|---|---|---|\n",
            self.iterations,
            self.env_steps as f64 / 1e6,
            self.minutes,
            window_episodes,
            pct(self.best_window_rate),
            pct(self.final_window_rate),
        );
        for m in &self.milestones {
            match m.reached {
                Some(r) => s.push_str(&format!(
                    "| {} | {} | {:.2} M | {:.1} |\n",
                    m.label,
                    r.iteration,
                    r.env_steps as f64 / 1e6,
                    r.minutes
                )),
                None => s.push_str(&format!("| {} | not reached | – | – |\n", m.label)),
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log row: 100 env steps per iteration at 10 steps/s (10 s each).
    fn row(i: u64, episodes: u64, rate: Option<f64>) -> Value {
        serde_json::json!({
            "iteration": i, "env_steps": (i + 1) * 100, "env_steps_per_s": 10.0,
            "success_episodes": episodes, "success_rate": rate,
        })
    }

    #[test]
    fn rates_count_over_trailing_windows_and_first_success_is_the_first_hit() {
        // Episodes per iteration 10; window 20 → the last two iterations.
        let rows = vec![
            row(0, 10, Some(0.0)),
            row(1, 10, Some(0.1)), // first success; window (0, 1): 1/20 = 5 %
            row(2, 10, Some(0.3)), // window (1, 2): 4/20 = 20 %
            row(3, 10, Some(0.0)), // window (2, 3): 3/20 = 15 %
            row(4, 0, None),       // no episodes: window (2, 3, 4) still 15 %
            row(5, 10, Some(0.6)), // window (3, 4, 5): 6/20 = 30 %
        ];
        let r = milestones(&rows, &[0.1, 0.25, 0.5], 20).unwrap();
        let at = |k: usize| r.milestones[k].reached.map(|x| x.iteration);
        assert_eq!(at(0), Some(1));
        assert_eq!(at(1), Some(2), "10 % first over a full window at iteration 2");
        assert_eq!(at(2), Some(5));
        assert_eq!(at(3), None);
        assert_eq!(r.best_window_rate, Some(0.3));
        assert_eq!(r.final_window_rate, Some(0.3));
        // Iteration 2 ends after 300 steps at 10 steps/s = 30 s.
        assert!((r.milestones[1].reached.unwrap().minutes - 0.5).abs() < 1e-12);
        assert_eq!(r.env_steps, 600);
        let md = r.markdown(20);
        assert!(md.contains("| 50 % success | not reached |") && md.contains("best 30.0 %"), "{md}");
    }

    #[test]
    fn a_single_lucky_iteration_below_the_window_does_not_count() {
        let rows = vec![row(0, 5, Some(1.0))];
        let r = milestones(&rows, &[0.1], 20).unwrap();
        assert!(r.milestones[0].reached.is_some());
        assert_eq!(r.milestones[1].reached, None);
        assert_eq!(r.best_window_rate, None);
    }

    #[test]
    fn rows_without_steps_are_named() {
        let rows = vec![row(0, 1, Some(0.0)), serde_json::json!({"iteration": 1})];
        let e = milestones(&rows, &[0.1], 20).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("env_steps"), "{e}");
    }
}
