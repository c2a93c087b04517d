//! Study outputs: CSV tables and the PNG figure (error against distance, switch distances).

use super::{TrialResult, median};
use plotters::prelude::*;
use std::path::Path;

/// Width of the distance bins of the error curves (metres).
const BIN_M: f32 = 0.25;

/// Writes `samples.csv` (one row per logged instant) and `trials.csv` (one row per trial) into
/// `dir`, each through a temporary file renamed into place.
pub fn write_csv(dir: &Path, results: &[TrialResult]) -> anyhow::Result<()> {
    let mut samples = String::from("trial,t_s,distance_m,state,error_m\n");
    for s in results.iter().flat_map(|r| &r.samples) {
        samples
            .push_str(&format!("{},{:.3},{:.4},{},{:.5}\n", s.trial, s.t, s.distance_m, s.state, s.error_m));
    }
    let mut trials = String::from("trial,acquired,switch_distance_m,reached,frames_rendered\n");
    for (i, r) in results.iter().enumerate() {
        let switch = r.switch_distance_m.map_or(String::new(), |d| format!("{d:.4}"));
        trials.push_str(&format!(
            "{i},{},{switch},{},{}\n",
            r.switch_distance_m.is_some(),
            r.reached,
            r.frames_rendered
        ));
    }
    physhsi_files::write_atomic(&dir.join("samples.csv"), samples.as_bytes())?;
    Ok(physhsi_files::write_atomic(&dir.join("trials.csv"), trials.as_bytes())?)
}

/// Median error per distance bin for the samples in the given states.
fn binned_medians(results: &[TrialResult], states: &[&str]) -> Vec<(f32, f32)> {
    let mut bins: std::collections::BTreeMap<i32, Vec<f32>> = Default::default();
    for s in results.iter().flat_map(|r| &r.samples) {
        if states.contains(&s.state) && s.error_m.is_finite() {
            bins.entry((s.distance_m / BIN_M).floor() as i32).or_default().push(s.error_m);
        }
    }
    bins.into_iter().map(|(k, v)| ((k as f32 + 0.5) * BIN_M, median(&v))).collect()
}

/// Draws the figure: (a) localization error against robot–object distance, coarse and fine
/// (every sample as a dot, the per-bin median as a line), (b) the histogram of switch
/// distances. Written through a temporary file renamed to `path`.
pub fn write_plot(path: &Path, results: &[TrialResult]) -> anyhow::Result<()> {
    Ok(physhsi_files::write_png(path, (1200, 480), |root| {
        let (left, right) = root.split_horizontally(720);
        let max_d = results.iter().flat_map(|r| &r.samples).map(|s| s.distance_m).fold(1.0f32, f32::max);
        let max_e = results
            .iter()
            .flat_map(|r| &r.samples)
            .map(|s| s.error_m)
            .filter(|e| e.is_finite())
            .fold(0.1f32, f32::max)
            .min(1.0);
        let mut chart = ChartBuilder::on(&left)
            .caption("(a) localization error vs distance", ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0f32..max_d * 1.05, 0f32..max_e * 1.05)?;
        chart.configure_mesh().x_desc("robot–object distance (m)").y_desc("position error (m)").draw()?;
        let groups: [(&str, &[&str], RGBColor); 2] = [
            ("coarse", &["coarse"], RGBColor(214, 39, 40)),
            ("fine / propagated", &["fine", "propagated"], RGBColor(31, 119, 180)),
        ];
        for (label, states, color) in groups {
            let dots = results
                .iter()
                .flat_map(|r| &r.samples)
                .filter(|s| states.contains(&s.state) && s.error_m.is_finite())
                .map(|s| Circle::new((s.distance_m, s.error_m.min(max_e)), 1, color.mix(0.25).filled()));
            chart.draw_series(dots)?;
            chart
                .draw_series(LineSeries::new(binned_medians(results, states), color.stroke_width(3)))?
                .label(format!("{label} (bin median)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3)));
        }
        chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;

        let switches: Vec<f32> = results.iter().filter_map(|r| r.switch_distance_m).collect();
        let bin = 0.2f32;
        let top = switches.iter().copied().fold(3.0f32, f32::max) + bin;
        let mut counts = vec![0u32; (top / bin).ceil() as usize];
        let last = counts.len() - 1;
        for d in &switches {
            counts[((d / bin).floor() as usize).min(last)] += 1;
        }
        let max_count = counts.iter().copied().max().unwrap_or(1).max(1);
        let acquired = switches.len();
        let mut hist = ChartBuilder::on(&right)
            .caption(
                format!("(b) switch distance ({acquired}/{} acquired)", results.len()),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(45)
            .build_cartesian_2d(0f32..top, 0u32..max_count + 1)?;
        hist.configure_mesh().x_desc("distance at coarse→fine switch (m)").y_desc("trials").draw()?;
        hist.draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = i as f32 * bin;
            Rectangle::new([(x0, 0), (x0 + bin, c)], RGBColor(31, 119, 180).mix(0.7).filled())
        }))?;
        Ok(())
    })?)
}
