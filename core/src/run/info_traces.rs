//! The per-step info values of one evaluation episode over time (`info_traces.png`), one panel
//! per value. A value named `command_<name>` is drawn dashed in the panel of `<name>`, so a
//! command-following task shows what was commanded beside what the robot did.

use plotters::prelude::*;
use std::path::Path;

/// One panel: the value's name and column, and the column of its command if the task reports
/// one.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Panel {
    /// The value's name.
    pub name: String,
    /// Its column in the info row.
    pub value: usize,
    /// The column of `command_<name>`, if present.
    pub command: Option<usize>,
}

/// The panels of the info values `names` (the commands go into their value's panel; a
/// `command_<name>` without a `<name>` keeps a panel of its own; `skip` names are left out).
pub fn panels(names: &[String], skip: &[&str]) -> Vec<Panel> {
    let find = |n: &str| names.iter().position(|m| m == n);
    names
        .iter()
        .enumerate()
        .filter(|(_, n)| !skip.contains(&n.as_str()))
        .filter(|(_, n)| n.strip_prefix("command_").is_none_or(|base| find(base).is_none()))
        .map(|(i, n)| Panel { name: n.clone(), value: i, command: find(&format!("command_{n}")) })
        .collect()
}

/// Draws `trace` (one info row per control step of `dt` s) as the `panels` into a PNG.
pub fn plot(path: &Path, title: &str, panels: &[Panel], dt: f32, trace: &[Vec<f32>]) -> anyhow::Result<()> {
    let rows = panels.len().div_ceil(2).max(1);
    let t_end = (trace.len().max(2) - 1) as f32 * dt;
    Ok(physhsi_files::write_png(path, (1000, 60 + 220 * rows as u32), |root| {
        let (top, body) = root.split_vertically(50);
        top.titled(title, ("sans-serif", 22))?;
        let cells = body.split_evenly((rows, 2));
        for (panel, area) in panels.iter().zip(cells.iter()) {
            let series = |col: usize| trace.iter().enumerate().map(move |(k, r)| (k as f32 * dt, r[col]));
            let cols: Vec<usize> = std::iter::once(panel.value).chain(panel.command).collect();
            let (lo, hi) = cols
                .iter()
                .flat_map(|&c| trace.iter().map(move |r| r[c]))
                .filter(|v| v.is_finite())
                .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
            let pad = ((hi - lo) * 0.1).max(1e-3);
            let mut chart = ChartBuilder::on(area)
                .caption(&panel.name, ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(28)
                .y_label_area_size(48)
                .build_cartesian_2d(0.0f32..t_end.max(dt), (lo - pad)..(hi + pad))?;
            chart.configure_mesh().x_desc("t (s)").draw()?;
            chart.draw_series(LineSeries::new(series(panel.value), BLUE.stroke_width(2)))?;
            if let Some(c) = panel.command {
                chart.draw_series(DashedLineSeries::new(series(c), 6, 4, BLACK.stroke_width(2)))?;
            }
        }
        Ok(())
    })?)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: &[&str]) -> Vec<String> {
        n.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn commands_join_the_panel_of_their_value() {
        let n = names(&["command_speed", "vel_x", "command_vel_x", "blow_up", "command_yaw"]);
        let p = panels(&n, &["blow_up"]);
        let got: Vec<_> = p.iter().map(|p| (p.name.as_str(), p.value, p.command)).collect();
        assert_eq!(got, [("command_speed", 0, None), ("vel_x", 1, Some(2)), ("command_yaw", 4, None)]);
    }

    #[test]
    fn a_trace_is_drawn_into_a_png() {
        let dir = tempfile::tempdir().unwrap();
        let n = names(&["vel_x", "command_vel_x"]);
        let trace: Vec<Vec<f32>> = (0..50).map(|k| vec![(k as f32 * 0.1).sin(), 0.5]).collect();
        let path = dir.path().join("t.png");
        plot(&path, "test", &panels(&n, &[]), 0.02, &trace).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
}
