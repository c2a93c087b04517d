//! `physhsi data …`: the data commands of this crate as a clap [`DataCommand`] the binary mounts.

use physhsi_files::say;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::clip::Clip;
use crate::export::export_npz;
use crate::format::write_clip;
use crate::import::{ImportOptions, clip_from_pt, is_motion_clip};
use crate::interp::QuatInterp;
use crate::library::load_clip_file;
use crate::pt::read_pt;
use crate::rsi::StablePose;
use crate::skills::SkillConfig;
use crate::tools::annotate::{annotate_object, split_stages};
use crate::tools::inspect::{summarize, write_png};
use crate::tools::mirror::mirror_clip;
use crate::tools::retime::retime_clip;
use crate::tools::smooth::{SmoothOptions, smooth_clip};

/// Motion-data commands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum DataCommand {
    /// Import released `.pt` files (a file, a folder, or a skill YAML) into canonical `.clip.npz`.
    Import {
        /// A `.pt` file, a folder of them (recursively), or a skill config `.yaml`.
        input: PathBuf,
        /// Output folder.
        #[arg(long, default_value = "motion_clips")]
        out: PathBuf,
        /// Skill label for single files (default: from the folder name).
        #[arg(long)]
        skill: Option<String>,
    },
    /// Export a `.pt` file's arrays (same keys, dtypes and shapes) as `.npz` for numpy.
    Export {
        /// The `.pt` file.
        input: PathBuf,
        /// Output `.npz`.
        #[arg(long)]
        npz: PathBuf,
    },
    /// Annotate a box track from contact key frames φ1 (pick-up) and φ2 (placement).
    Annotate {
        /// Clip (`.pt` or `.clip.npz`).
        clip: PathBuf,
        /// φ1: frame where the hands pick the object up.
        #[arg(long)]
        pick_up: usize,
        /// φ2: frame where the object is placed.
        #[arg(long)]
        place: usize,
        /// Box size x,y,z in metres.
        #[arg(long, value_delimiter = ',', num_args = 3)]
        size: Option<Vec<f32>>,
        /// Output `.clip.npz`.
        #[arg(long)]
        out: PathBuf,
    },
    /// Split an annotated clip into pickUp / carryWith / putDown stage clips.
    Split {
        /// Annotated clip (`.clip.npz`).
        clip: PathBuf,
        /// Output folder.
        #[arg(long)]
        out_dir: PathBuf,
        /// Frames of overlap added on each side of a stage.
        #[arg(long, default_value_t = 0)]
        margin: usize,
    },
    /// Zero-phase smoothing (Butterworth filtfilt) with the jitter before and after.
    Smooth {
        /// Clip (`.pt` or `.clip.npz`).
        clip: PathBuf,
        /// Cut-off frequency in Hz.
        #[arg(long, default_value_t = 6.0)]
        cutoff_hz: f32,
        /// Leave the root trajectory unfiltered.
        #[arg(long)]
        no_root: bool,
        /// Output `.clip.npz`.
        #[arg(long)]
        out: PathBuf,
    },
    /// Mirror a clip left–right (world y → −y, left ↔ right joints and bodies).
    Mirror {
        /// Clip (`.pt` or `.clip.npz`).
        clip: PathBuf,
        /// Output `.clip.npz`.
        #[arg(long)]
        out: PathBuf,
    },
    /// Play a clip faster or slower (speed 1.25 = 25 % quicker), at its own frame rate.
    Retime {
        /// Clip (`.pt` or `.clip.npz`).
        clip: PathBuf,
        /// Playback speed, in [0.25, 4].
        #[arg(long)]
        speed: f32,
        /// Output `.clip.npz`.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print a clip summary and write a PNG.
    Inspect {
        /// Clip (`.pt` or `.clip.npz`).
        clip: PathBuf,
        /// PNG to write (default: `<clip name>.png` in the current folder; the data folder may be
        /// shared or read-only, so nothing is written next to the clip).
        #[arg(long)]
        png: Option<PathBuf>,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
}

impl DataCommand {
    /// Runs the command.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            DataCommand::Import { input, out, skill } => import(&input, &out, skill),
            DataCommand::Export { input, npz } => {
                let archive = read_pt(&input)?;
                let report = export_npz(&archive, &npz)?;
                for (k, d, s) in &report.written {
                    say!("{k}: {d} {s:?}");
                }
                for (k, kind) in &report.skipped {
                    say!("{k}: skipped ({kind} has no array form)");
                }
                say!("wrote {} ({} arrays)", npz.display(), report.written.len());
                Ok(())
            }
            DataCommand::Annotate { clip, pick_up, place, size, out } => {
                let mut c = load(&clip)?;
                let size = size.map(|v| [v[0], v[1], v[2]]);
                annotate_object(&mut c, pick_up, place, size)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", clip.display()))?;
                save(&out, &c)
            }
            DataCommand::Split { clip, out_dir, margin } => {
                let c = load(&clip)?;
                let parts =
                    split_stages(&c, margin).map_err(|e| anyhow::anyhow!("{}: {e}", clip.display()))?;
                std::fs::create_dir_all(&out_dir).with_context(|| format!("{}", out_dir.display()))?;
                for p in &parts {
                    save(&out_dir.join(format!("{}.clip.npz", p.name)), p)?;
                }
                Ok(())
            }
            DataCommand::Smooth { clip, cutoff_hz, no_root, out } => {
                let mut c = load(&clip)?;
                let opts = SmoothOptions { cutoff_hz, root: !no_root, ..SmoothOptions::default() };
                let [(jb, rb), (ja, ra)] = smooth_clip(&mut c, &opts).map_err(anyhow::Error::msg)?;
                say!("jitter (RMS jerk) joints {jb:.1} → {ja:.1} rad/s³, root {rb:.2} → {ra:.2} m/s³");
                save(&out, &c)
            }
            DataCommand::Mirror { clip, out } => {
                let c = load(&clip)?;
                save(&out, &mirror_clip(&c).map_err(|e| anyhow::anyhow!("{}: {e}", clip.display()))?)
            }
            DataCommand::Retime { clip, speed, out } => {
                let c = load(&clip)?;
                let r = retime_clip(&c, speed, QuatInterp::Slerp)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", clip.display()))?;
                save(&out, &r)
            }
            DataCommand::Inspect { clip, png, json } => {
                let c = load(&clip)?;
                let s = summarize(&c);
                if json {
                    say!("{}", serde_json::to_string_pretty(&s)?);
                } else {
                    print!("{}", s.to_text());
                }
                let png = png.unwrap_or_else(|| PathBuf::from(format!("{}.png", c.name)));
                write_png(&c, &png).map_err(anyhow::Error::msg)?;
                say!("wrote {}", png.display());
                Ok(())
            }
        }
    }
}

fn load(path: &Path) -> anyhow::Result<Clip> {
    Ok(load_clip_file(path, None, None)?)
}

fn save(path: &Path, clip: &Clip) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("{}", dir.display()))?;
    }
    write_clip(path, clip)?;
    say!("wrote {} ({} frames)", path.display(), clip.frames());
    Ok(())
}

fn collect_pt(dir: &Path, out: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect_pt(&p, out)?;
        } else if p.extension().is_some_and(|e| e == "pt") {
            out.push(p);
        }
    }
    Ok(())
}

/// Imports one file into `out_dir`: motion clips become `<stem>.clip.npz`, stable poses
/// `<stem>.pose.json`.
fn import_file(file: &Path, out_dir: &Path, skill: Option<String>) -> anyhow::Result<String> {
    let archive = read_pt(file)?;
    std::fs::create_dir_all(out_dir).with_context(|| format!("{}", out_dir.display()))?;
    let stem = file.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    if is_motion_clip(&archive) {
        let clip = clip_from_pt(&archive, &ImportOptions { skill, ..ImportOptions::default() })?;
        let out = out_dir.join(format!("{stem}.clip.npz"));
        write_clip(&out, &clip)?;
        let object =
            clip.object.as_ref().map_or("no object".to_owned(), |o| format!("{:?} by {}", o.kind, o.rule));
        Ok(format!("{} → {} ({} frames, {object})", file.display(), out.display(), clip.frames()))
    } else {
        let pose = StablePose::from_pt(&archive)
            .map_err(anyhow::Error::msg)
            .with_context(|| "neither a motion clip nor a stable pose")?;
        let out = out_dir.join(format!("{stem}.pose.json"));
        let tmp = out.with_extension("json.tmp");
        std::fs::write(&tmp, serde_json::to_vec_pretty(&pose)?)
            .with_context(|| format!("{}", tmp.display()))?;
        std::fs::rename(&tmp, &out).with_context(|| format!("{}", out.display()))?;
        Ok(format!("{} → {} (stable pose)", file.display(), out.display()))
    }
}

fn import(input: &Path, out: &Path, skill: Option<String>) -> anyhow::Result<()> {
    let is_yaml = input.extension().is_some_and(|e| e == "yaml" || e == "yml");
    let mut jobs: Vec<(PathBuf, PathBuf, Option<String>)> = Vec::new();
    if is_yaml {
        let cfg = SkillConfig::read(input)?;
        for s in &cfg.skills {
            jobs.extend(s.clips.iter().map(|c| (c.file.clone(), out.join(&s.name), Some(s.name.clone()))));
        }
    } else if input.is_dir() {
        let mut files = Vec::new();
        collect_pt(input, &mut files)?;
        for f in files {
            let rel = f.parent().and_then(|p| p.strip_prefix(input).ok()).unwrap_or(Path::new(""));
            jobs.push((f.clone(), out.join(rel), skill.clone()));
        }
    } else if input.is_file() {
        jobs.push((input.to_path_buf(), out.to_path_buf(), skill));
    } else {
        bail!("{}: no such file or folder", input.display());
    }
    let mut failed = 0;
    for (file, dir, skill) in &jobs {
        match import_file(file, dir, skill.clone()) {
            Ok(line) => say!("{line}"),
            Err(e) => {
                failed += 1;
                eprintln!("error: {e:#}");
            }
        }
    }
    say!("imported {} of {} files", jobs.len() - failed, jobs.len());
    if failed > 0 {
        bail!("{failed} of {} files failed to import", jobs.len());
    }
    Ok(())
}
