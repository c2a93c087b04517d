//! Renders the collision model as a PNG: front and side orthographic views of every box, coloured
//! by interaction group, with the ground line (`docs/collision_model.png`), written atomically.

use crate::error::{Result, SimError};
use crate::world::{ShapeInstance, ShapeKind};
use physhsi_math::Vec3;
use plotters::prelude::*;
use std::path::Path;

/// Maps a world point to the horizontal axis of a view.
type Projection = fn(&Vec3) -> f32;

/// The 12 edges of a box as pairs of world points.
fn box_edges(s: &ShapeInstance, h: &Vec3) -> Vec<(Vec3, Vec3)> {
    let corner = |i: usize| {
        let sign = |bit: usize| if i & bit == 0 { -1.0 } else { 1.0 };
        s.pos + s.rot * Vec3::new(sign(1) * h.x, sign(2) * h.y, sign(4) * h.z)
    };
    let mut edges = Vec::with_capacity(12);
    for i in 0..8 {
        for bit in [1, 2, 4] {
            if i & bit == 0 {
                edges.push((corner(i), corner(i | bit)));
            }
        }
    }
    edges
}

fn colour(name: &str) -> RGBColor {
    let n = name.trim_start_matches("robot/");
    if n.starts_with("left_hip") || n.starts_with("left_knee") || n.starts_with("left_ankle") {
        RGBColor(31, 119, 180)
    } else if n.starts_with("right_hip") || n.starts_with("right_knee") || n.starts_with("right_ankle") {
        RGBColor(44, 160, 44)
    } else if n.contains("elbow") || n.contains("hand") {
        RGBColor(214, 39, 40)
    } else if n.contains("shoulder") {
        RGBColor(148, 103, 189)
    } else if name.starts_with("robot/") {
        RGBColor(255, 127, 14)
    } else {
        RGBColor(90, 90, 90)
    }
}

/// Draws `shapes` (from [`crate::World::collision_shapes`]) into a 1200 × 800 PNG at `path`:
/// left the front view (y, z), right the side view (x, z). Hidden shapes are skipped.
pub fn draw_collision_model(shapes: &[ShapeInstance], path: &Path, title: &str) -> Result<()> {
    physhsi_files::write_png(path, (1200, 800), |root| {
        let root = root.titled(title, ("sans-serif", 24))?;
        let panels = root.split_evenly((1, 2));
        let views: [(&str, Projection); 2] = [("front view: y (m)", |p| -p.y), ("side view: x (m)", |p| p.x)];
        for (area, (label, horizontal)) in panels.iter().zip(views) {
            let mut chart = ChartBuilder::on(area)
                .margin(15)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(-0.6f32..0.6f32, -0.05f32..1.45f32)?;
            chart.configure_mesh().x_desc(label).y_desc("z (m)").draw()?;
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(-0.6, 0.0), (0.6, 0.0)],
                BLACK.stroke_width(2),
            )))?;
            for s in shapes.iter().filter(|s| s.enabled) {
                let ShapeKind::Box { half_extents } = s.kind else { continue };
                let style = colour(&s.name).stroke_width(2);
                let lines = box_edges(s, &half_extents).into_iter().map(|(a, b)| {
                    PathElement::new(vec![(horizontal(&a), a.z), (horizontal(&b), b.z)], style)
                });
                chart.draw_series(lines)?;
            }
        }
        Ok(())
    })
    .map_err(|e| SimError::Plot { path: e.path, message: e.message })
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_math::Quat;

    #[test]
    fn a_box_has_twelve_edges_of_its_three_lengths() {
        let s = ShapeInstance {
            name: "b".into(),
            kind: ShapeKind::Box { half_extents: Vec3::new(0.1, 0.2, 0.3) },
            pos: Vec3::new(1.0, 0.0, 0.0),
            rot: Quat::from_euler_angles(0.0, 0.0, 0.5),
            enabled: true,
        };
        let ShapeKind::Box { half_extents } = s.kind else { unreachable!() };
        let mut lengths: Vec<f32> =
            box_edges(&s, &half_extents).iter().map(|(a, b)| (a - b).norm()).collect();
        lengths.sort_by(f32::total_cmp);
        assert_eq!(lengths.len(), 12);
        for (k, expect) in [0.2f32, 0.4, 0.6].iter().enumerate() {
            for l in &lengths[4 * k..4 * k + 4] {
                assert!((l - expect).abs() < 1e-5, "{l} vs {expect}");
            }
        }
    }
}
