//! Clip inspection: a text summary (frames, duration, speed statistics, object track, key
//! frames) and a PNG (root trajectory from above, with the object, and joint curves).

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::clip::Clip;
use crate::derived::linear_velocity;
use crate::tools::smooth::clip_jitter;

/// Summary statistics of a clip.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Summary {
    /// Clip name.
    pub name: String,
    /// Frames.
    pub frames: usize,
    /// Frame rate (Hz).
    pub fps: f32,
    /// Duration (s).
    pub duration: f32,
    /// Mean horizontal pelvis speed (m/s).
    pub mean_speed: f32,
    /// Maximum horizontal pelvis speed (m/s).
    pub max_speed: f32,
    /// Net horizontal displacement first → last frame (m).
    pub displacement: f32,
    /// Pelvis height range (m).
    pub pelvis_z: (f32, f32),
    /// Jitter (joints rad/s³, root m/s³).
    pub jitter: (f32, f32),
    /// Object kind, rule, first and last position.
    pub object: Option<(String, String, [f32; 3], [f32; 3])>,
    /// Key frames `(name, frame)`.
    pub key_frames: Vec<(String, usize)>,
}

/// Computes the summary of a clip.
pub fn summarize(clip: &Clip) -> Summary {
    let speeds: Vec<f32> = linear_velocity(clip).iter().map(|v| v.xy().norm()).collect();
    let t = clip.frames();
    let zs = (0..t).map(|i| clip.root_pos[3 * i + 2]);
    let d = clip.root_pos_at(t - 1) - clip.root_pos_at(0);
    Summary {
        name: clip.name.clone(),
        frames: t,
        fps: clip.fps,
        duration: clip.duration(),
        mean_speed: speeds.iter().sum::<f32>() / t as f32,
        max_speed: speeds.iter().cloned().fold(0.0, f32::max),
        displacement: d.xy().norm(),
        pelvis_z: zs.fold((f32::MAX, f32::MIN), |(lo, hi), z| (lo.min(z), hi.max(z))),
        jitter: clip_jitter(clip),
        object: clip.object.as_ref().map(|o| {
            let n = o.pos.len();
            (
                format!("{:?}", o.kind),
                o.rule.clone(),
                [o.pos[0], o.pos[1], o.pos[2]],
                [o.pos[n - 3], o.pos[n - 2], o.pos[n - 1]],
            )
        }),
        key_frames: clip.key_frames.iter().map(|k| (k.name.clone(), k.frame)).collect(),
    }
}

impl Summary {
    /// Human-readable text.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "clip {}: {} frames at {} Hz ({:.2} s)",
            self.name, self.frames, self.fps, self.duration
        );
        let _ = writeln!(
            s,
            "  pelvis speed: mean {:.3} m/s, max {:.3} m/s; net displacement {:.3} m",
            self.mean_speed, self.max_speed, self.displacement
        );
        let _ = writeln!(s, "  pelvis z: {:.3} … {:.3} m", self.pelvis_z.0, self.pelvis_z.1);
        let _ = writeln!(
            s,
            "  jitter (RMS jerk): joints {:.1} rad/s³, root {:.2} m/s³",
            self.jitter.0, self.jitter.1
        );
        match &self.object {
            Some((kind, rule, a, b)) => {
                let _ = writeln!(
                    s,
                    "  object: {kind} ({rule}), from ({:.3}, {:.3}, {:.3}) to ({:.3}, {:.3}, {:.3})",
                    a[0], a[1], a[2], b[0], b[1], b[2]
                );
            }
            None => s.push_str("  object: none\n"),
        }
        if self.key_frames.is_empty() {
            s.push_str("  key frames: none\n");
        }
        for (name, f) in &self.key_frames {
            let _ = writeln!(s, "  key frame {name}: {f}");
        }
        s
    }
}

/// Writes the inspection PNG: left, the pelvis (and object) path from above; right, the leg and
/// waist joint angles over time.
pub fn write_png(clip: &Clip, path: &Path) -> Result<(), String> {
    physhsi_files::write_png(path, (1200, 500), |root| {
        let (left, right) = root.split_horizontally(500);
        let t = clip.frames();
        let mut xs: Vec<f32> = (0..t).map(|i| clip.root_pos[3 * i]).collect();
        let mut ys: Vec<f32> = (0..t).map(|i| clip.root_pos[3 * i + 1]).collect();
        if let Some(o) = &clip.object {
            xs.extend(o.pos.chunks_exact(3).map(|p| p[0]));
            ys.extend(o.pos.chunks_exact(3).map(|p| p[1]));
        }
        let range = |v: &[f32]| {
            let (lo, hi) = v.iter().fold((f32::MAX, f32::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            let c = 0.5 * (lo + hi);
            (c, (hi - lo).max(0.5))
        };
        let ((cx, wx), (cy, wy)) = (range(&xs), range(&ys));
        let half = 0.55 * wx.max(wy);
        let mut top = ChartBuilder::on(&left)
            .caption(format!("{}: pelvis path (top view)", clip.name), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(cx - half..cx + half, cy - half..cy + half)?;
        top.configure_mesh().x_desc("x (m)").y_desc("y (m)").draw()?;
        top.draw_series(LineSeries::new(
            (0..t).map(|i| (clip.root_pos[3 * i], clip.root_pos[3 * i + 1])),
            &BLUE,
        ))?
        .label("pelvis")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 15, y)], BLUE));
        if let Some(o) = &clip.object {
            top.draw_series(LineSeries::new(o.pos.chunks_exact(3).map(|p| (p[0], p[1])), &RED))?
                .label(format!("{:?}", o.kind))
                .legend(|(x, y)| PathElement::new([(x, y), (x + 15, y)], RED));
        }
        top.draw_series(std::iter::once(Circle::new(
            (clip.root_pos[0], clip.root_pos[1]),
            4,
            BLACK.filled(),
        )))?;
        top.configure_series_labels().border_style(BLACK).background_style(WHITE).draw()?;
        let j = clip.num_joints();
        let shown = [0usize, 3, 4, 6, 9, 12, 14];
        let (lo, hi) = shown.iter().flat_map(|&k| (0..t).map(move |i| (i, k))).fold(
            (f32::MAX, f32::MIN),
            |(a, b), (i, k)| {
                let v = clip.joint_pos[i * j + k];
                (a.min(v), b.max(v))
            },
        );
        let mut curves = ChartBuilder::on(&right)
            .caption("joint angles", ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.0..clip.duration().max(1e-3), (lo - 0.1)..(hi + 0.1))?;
        curves.configure_mesh().x_desc("time (s)").y_desc("rad").draw()?;
        for (n, &k) in shown.iter().enumerate() {
            let color = Palette99::pick(n).to_rgba();
            curves
                .draw_series(LineSeries::new(
                    (0..t).map(|i| (i as f32 / clip.fps, clip.joint_pos[i * j + k])),
                    color,
                ))?
                .label(clip.joint_names[k].trim_end_matches("_joint").to_owned())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 15, y)], color));
        }
        curves.configure_series_labels().border_style(BLACK).background_style(WHITE).draw()?;
        Ok(())
    })
    .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::derived::tests::synthetic_clip;
    use physhsi_math::Vec3;

    #[test]
    fn summary_speeds_and_png() {
        let clip = synthetic_clip(121, 60.0, Vec3::new(0.3, 0.4, 0.0), Vec3::zeros());
        let s = summarize(&clip);
        assert_eq!(s.frames, 121);
        assert!((s.duration - 2.0).abs() < 1e-6);
        assert!((s.mean_speed - 0.5).abs() < 1e-3 && (s.max_speed - 0.5).abs() < 1e-3, "{s:?}");
        assert!((s.displacement - 1.0).abs() < 1e-4);
        assert!(s.to_text().contains("121 frames"));
        let dir = tempfile::tempdir().expect("tmp");
        let png = dir.path().join("c.png");
        write_png(&clip, &png).expect("plots");
        let bytes = std::fs::read(&png).expect("png exists");
        assert_eq!(&bytes[1..4], b"PNG");
        assert!(bytes.len() > 5000, "a real image, {} bytes", bytes.len());
    }
}
