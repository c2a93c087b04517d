//! Root trajectories of evaluation episodes, drawn in the frame of the task's object where the
//! episode found it (at the origin, its +x along the plot's x; each episode's object footprint
//! outlined), like the paper's spatial-generalization figure; a moving object's own path in
//! blue, the other scene objects (platforms, goals) as crosses.

use physhsi_math::{Vec3, heading};
use plotters::prelude::*;
use std::path::Path;

/// One episode's pelvis path in the object frame and whether it succeeded.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// (x, y) points in the object's frame (m).
    pub points: Vec<(f32, f32)>,
    /// Outcome.
    pub success: bool,
    /// Half length and half width of the episode's object footprint (m), centred on the origin.
    pub footprint: (f32, f32),
    /// The object's own path in the same frame (a carried box moves; a chair stays at the
    /// origin).
    pub object_points: Vec<(f32, f32)>,
    /// The other scene objects' centres at the episode's start, in the same frame.
    pub marks: Vec<(f32, f32)>,
}

/// Expresses world pelvis positions in the horizontal frame of an object at `object_pos` with
/// heading `object_yaw`.
pub fn to_object_frame(path: &[Vec3], object_pos: &Vec3, object_yaw: f32) -> Vec<(f32, f32)> {
    let (s, c) = object_yaw.sin_cos();
    path.iter()
        .map(|p| {
            let d = p - object_pos;
            (c * d.x + s * d.y, -s * d.x + c * d.y)
        })
        .collect()
}

/// The heading of a world orientation (re-exported for callers building object frames).
pub fn yaw_of(rot: &physhsi_math::Quat) -> f32 {
    heading(rot)
}

/// Draws the trajectories (green: success, red: failure) into a PNG (through a temporary file).
pub fn plot(path: &Path, title: &str, trajectories: &[Trajectory]) -> anyhow::Result<()> {
    let extent = trajectories
        .iter()
        .flat_map(|t| t.points.iter().chain(&t.object_points).chain(&t.marks))
        .fold(1.0f32, |m, (x, y)| m.max(x.abs()).max(y.abs()))
        .min(10.0)
        * 1.05;
    Ok(physhsi_files::write_png(path, (800, 800), |root| {
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-extent..extent, -extent..extent)?;
        chart.configure_mesh().x_desc("x along the object's heading (m)").y_desc("y (m)").draw()?;
        for t in trajectories {
            let colour = if t.success { GREEN.mix(0.6) } else { RED.mix(0.6) };
            chart.draw_series(LineSeries::new(t.points.iter().copied(), colour))?;
            if let Some(&start) = t.points.first() {
                chart.draw_series(std::iter::once(Circle::new(start, 3, colour.filled())))?;
            }
        }
        chart.draw_series(trajectories.iter().map(|t| {
            let (hx, hy) = t.footprint;
            Rectangle::new([(-hx, -hy), (hx, hy)], BLACK.mix(0.4).stroke_width(1))
        }))?;
        for t in trajectories {
            chart.draw_series(LineSeries::new(t.object_points.iter().copied(), BLUE.mix(0.6)))?;
            chart.draw_series(t.marks.iter().map(|&m| Cross::new(m, 4, BLACK.mix(0.6))))?;
        }
        Ok(())
    })?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_ahead_of_a_turned_object_land_on_its_x_axis() {
        let object = Vec3::new(1.0, 1.0, 0.4);
        let yaw = std::f32::consts::FRAC_PI_2; // the object faces world +y
        let pts = to_object_frame(&[Vec3::new(1.0, 3.0, 0.8)], &object, yaw);
        assert!((pts[0].0 - 2.0).abs() < 1e-5 && pts[0].1.abs() < 1e-5, "{pts:?}");
    }
}
