//! Learning curves: a PNG of a training run's per-iteration log (`train.jsonl`), written at the
//! end of training and by `physhsi curves <run-dir>` for a run in progress or interrupted.
//!
//! Six panels over environment steps: episode return, episode length, the reward channels
//! (total, env, style), the success rate of the episodes that ended (those from default starts,
//! graded by the task's success test as the evaluation does), discriminator accuracy and the
//! sample throughput, each a trailing mean over 25 iterations. A panel whose key is absent
//! from the log (a task without a success test) is drawn empty with "not logged".

use anyhow::{Context, bail};
use plotters::prelude::*;
use std::path::Path;

/// One plotted series: a label and a dotted JSON path into each log line.
struct Series {
    label: &'static str,
    key: &'static str,
}

/// One panel: a title and its series.
struct Panel {
    title: &'static str,
    series: &'static [Series],
}

const PANELS: [Panel; 6] = [
    Panel { title: "episode return", series: &[Series { label: "return", key: "episode_return" }] },
    Panel {
        title: "episode length (steps, 50 Hz)",
        series: &[Series { label: "length", key: "episode_length" }],
    },
    Panel {
        title: "reward per step",
        series: &[
            Series { label: "total", key: "reward_total" },
            Series { label: "env", key: "reward_env" },
            Series { label: "style", key: "reward_style" },
        ],
    },
    Panel {
        title: "success (episodes from default starts)",
        series: &[Series { label: "success", key: "success_rate" }],
    },
    Panel { title: "discriminator accuracy", series: &[Series { label: "accuracy", key: "disc_accuracy" }] },
    Panel { title: "env steps / s", series: &[Series { label: "steps/s", key: "env_steps_per_s" }] },
];

/// The log's rows as JSON values; a line that is not JSON names the file and the line.
pub(crate) fn read_log(path: &Path) -> anyhow::Result<Vec<serde_json::Value>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .with_context(|| format!("{} line {}: not a JSON object", path.display(), i + 1))
        })
        .collect()
}

/// The finite value at a dotted path (`info.success`), if present.
fn lookup(row: &serde_json::Value, key: &str) -> Option<f64> {
    key.split('.').try_fold(row, |v, k| v.get(k))?.as_f64().filter(|v| v.is_finite())
}

/// `(env_steps, value)` points of one key over the rows.
fn points(rows: &[serde_json::Value], key: &str) -> Vec<(f64, f64)> {
    rows.iter().filter_map(|r| Some((lookup(r, "env_steps")?, lookup(r, key)?))).collect()
}

/// Iterations a plotted value is averaged over (a trailing mean): single iterations hold a few
/// dozen episodes, too few to read a trend from.
const SMOOTHING: usize = 25;

/// The trailing mean of each point's value over the last `window` points (fewer at the start).
fn smoothed(points: &[(f64, f64)], window: usize) -> Vec<(f64, f64)> {
    let mut sum = 0.0;
    points
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| {
            sum += y;
            if i >= window {
                sum -= points[i - window].1;
            }
            (x, sum / (i + 1).min(window) as f64)
        })
        .collect()
}

/// Draws the learning curves of `run_dir/train.jsonl` into `out` (through a temporary file).
pub fn plot_run(run_dir: &Path, out: &Path) -> anyhow::Result<()> {
    let log = run_dir.join("train.jsonl");
    let rows = read_log(&log)?;
    if rows.is_empty() {
        bail!("{}: no iterations logged yet", log.display());
    }
    Ok(physhsi_files::write_png(out, (1500, 900), |root| {
        let title = format!("learning curves: {}", run_dir.display());
        let root = root.titled(&title, ("sans-serif", 24))?;
        for (area, panel) in root.split_evenly((2, 3)).iter().zip(&PANELS) {
            draw_panel(area, panel, &rows)?;
        }
        Ok(())
    })?)
}

fn draw_panel(
    area: &physhsi_files::Canvas<'_>,
    panel: &Panel,
    rows: &[serde_json::Value],
) -> Result<(), physhsi_files::DrawError> {
    let data: Vec<Vec<(f64, f64)>> =
        panel.series.iter().map(|s| smoothed(&points(rows, s.key), SMOOTHING)).collect();
    let all = data.iter().flatten();
    let (x0, x1) = all.clone().fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (y0, y1) = all.fold((f64::MAX, f64::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    let empty = data.iter().all(|d| d.is_empty());
    let (x0, x1) = if empty || x1 <= x0 { (0.0, 1.0) } else { (x0, x1) };
    // A flat series gets a visible band around it (a constant 0 % success, say).
    let pad = if empty { 1.0 } else { ((y1 - y0) * 0.05).max(0.05 * y0.abs().max(y1.abs())).max(0.05) };
    let (y0, y1) = if empty { (0.0, 1.0) } else { (y0 - pad, y1 + pad) };
    let caption = if empty { format!("{} (not logged)", panel.title) } else { panel.title.to_string() };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("env steps")
        .x_label_formatter(&|x| format!("{:.2e}", x))
        .y_label_formatter(&|y| if y.abs() < 10.0 { format!("{y:.2}") } else { format!("{y:.0}") })
        .draw()?;
    for (i, (series, pts)) in panel.series.iter().zip(data).enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(pts, colour.stroke_width(2)))?
            .label(series.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 15, y)], colour));
    }
    if panel.series.len() > 1 {
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_resolve_through_nested_objects_and_skip_non_finite_values() {
        let row: serde_json::Value =
            serde_json::from_str(r#"{"env_steps": 10, "info": {"success": 0.25}, "kl": null}"#).unwrap();
        assert_eq!(lookup(&row, "info.success"), Some(0.25));
        assert_eq!(lookup(&row, "kl"), None);
        assert_eq!(lookup(&row, "missing.key"), None);
        assert_eq!(points(&[row], "info.success"), vec![(10.0, 0.25)]);
    }

    #[test]
    fn smoothing_is_a_trailing_mean_that_starts_short() {
        let pts = [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (3.0, 7.0)];
        assert_eq!(smoothed(&pts, 2), vec![(0.0, 1.0), (1.0, 2.0), (2.0, 4.0), (3.0, 6.0)]);
        assert_eq!(smoothed(&pts, 10)[3], (3.0, 4.0));
    }

    #[test]
    fn a_log_becomes_a_png_and_a_bad_line_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let lines: Vec<String> = (0..5)
            .map(|i| {
                format!(
                    r#"{{"env_steps": {}, "episode_return": {}, "reward_total": 0.1, "info": {{"success": 0.0}}}}"#,
                    i * 100,
                    i
                )
            })
            .collect();
        std::fs::write(dir.path().join("train.jsonl"), lines.join("\n")).unwrap();
        let out = dir.path().join("curves.png");
        plot_run(dir.path(), &out).unwrap();
        let png = std::fs::read(&out).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        std::fs::write(dir.path().join("train.jsonl"), "{\"env_steps\": 1}\nnot json\n").unwrap();
        let e = plot_run(dir.path(), &out).unwrap_err().to_string();
        assert!(e.contains("line 2"), "{e}");
    }
}
