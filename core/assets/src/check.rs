//! `physhsi assets`: checks a data folder against the layout the project reads and names
//! every missing piece — the G1 URDF and each mesh it refers to, the skill configs and each
//! clip they list, the joint order and the stable sitting poses.

use std::path::{Path, PathBuf};

use crate::Assets;

/// One expected file or folder and whether it is there.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Expected {
    /// Where it should be.
    pub path: PathBuf,
    /// What it is.
    pub what: String,
    /// Whether it exists.
    pub present: bool,
}

/// The skill configs of the released tasks (`data/physhsi/config/<name>.yaml`).
pub const SKILL_CONFIGS: [&str; 6] =
    ["carrybox", "sitdown", "liedown", "standup", "styleloco_dinosaur", "styleloco_highknee"];

/// Stable sitting poses the release ships (`stable_sit_pos/*.pt`).
pub const STABLE_POSES: usize = 136;

fn expect(out: &mut Vec<Expected>, path: PathBuf, what: impl Into<String>) -> bool {
    let present = path.exists();
    out.push(Expected { path, what: what.into(), present });
    present
}

/// The values of `key="…"` attributes in `text`, in order.
fn attribute_values<'t>(text: &'t str, key: &str) -> Vec<&'t str> {
    let pat = format!("{key}=\"");
    text.match_indices(&pat)
        .filter_map(|(i, _)| {
            let rest = &text[i + pat.len()..];
            rest.find('"').map(|end| &rest[..end])
        })
        .collect()
}

/// The `file:` entries of a skill config, as written.
fn yaml_files(text: &str) -> Vec<&str> {
    text.lines()
        .filter_map(|l| l.trim().trim_start_matches("- ").strip_prefix("file:"))
        .map(str::trim)
        .collect()
}

impl Assets {
    /// Everything the project reads from this folder, each with its presence.
    pub fn check(&self) -> Vec<Expected> {
        let mut out = Vec::new();
        let urdf = self.g1_urdf();
        if expect(&mut out, urdf.clone(), "the G1 29-DoF URDF (Unitree, BSD-3)")
            && let Ok(text) = std::fs::read_to_string(&urdf)
        {
            let base = urdf.parent().unwrap_or(Path::new("."));
            let mut meshes: Vec<&str> = attribute_values(&text, "filename");
            meshes.sort_unstable();
            meshes.dedup();
            for m in meshes {
                expect(&mut out, base.join(m), "a G1 mesh the URDF refers to");
            }
        }
        expect(&mut out, self.joint_id_file(), "the joint order (joint_id.txt)");
        for name in SKILL_CONFIGS {
            let cfg = self.skill_config(name);
            if expect(&mut out, cfg.clone(), format!("the `{name}` skill config"))
                && let Ok(text) = std::fs::read_to_string(&cfg)
            {
                let base = cfg.parent().unwrap_or(Path::new("."));
                for f in yaml_files(&text) {
                    expect(&mut out, base.join(f), format!("a motion clip of `{name}`"));
                }
            }
        }
        let dir = self.stable_sit_dir();
        if expect(&mut out, dir.clone(), "the stable sitting poses folder") {
            let n = std::fs::read_dir(&dir)
                .map(|d| {
                    d.filter_map(Result::ok)
                        .filter(|e| e.path().extension().is_some_and(|x| x == "pt"))
                        .count()
                })
                .unwrap_or(0);
            out.push(Expected {
                path: dir,
                what: format!("{STABLE_POSES} stable sitting poses (found {n})"),
                present: n == STABLE_POSES,
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_folder_misses_the_urdf_configs_and_poses() {
        let dir = tempfile::tempdir().unwrap();
        let missing: Vec<Expected> =
            Assets::at(dir.path()).check().into_iter().filter(|e| !e.present).collect();
        let whats: Vec<&str> = missing.iter().map(|e| e.what.as_str()).collect();
        assert!(whats.iter().any(|w| w.contains("URDF")), "{whats:?}");
        assert!(whats.iter().any(|w| w.contains("`sitdown` skill config")), "{whats:?}");
        assert!(whats.iter().any(|w| w.contains("stable sitting")), "{whats:?}");
    }

    #[test]
    fn a_config_names_its_missing_clips() {
        let dir = tempfile::tempdir().unwrap();
        let cfg = dir.path().join("data/physhsi/config");
        std::fs::create_dir_all(&cfg).unwrap();
        std::fs::write(
            cfg.join("sitdown.yaml"),
            "motions:\n  sitDown:\n    - file: ../dataset/a.pt\n      weight: 2.0\n    - file: ../dataset/b.pt\n",
        )
        .unwrap();
        std::fs::create_dir_all(dir.path().join("data/physhsi/dataset")).unwrap();
        std::fs::write(dir.path().join("data/physhsi/dataset/a.pt"), b"x").unwrap();
        let report = Assets::at(dir.path()).check();
        let clips: Vec<&Expected> = report.iter().filter(|e| e.what.contains("clip of `sitdown`")).collect();
        assert_eq!(clips.len(), 2);
        assert!(clips[0].present && !clips[1].present, "{clips:?}");
        assert!(clips[1].path.ends_with("b.pt"));
    }

    #[test]
    fn the_shared_folder_is_complete() {
        let assets = crate::assets_or_skip!();
        let missing: Vec<_> = assets.check().into_iter().filter(|e| !e.present).collect();
        assert!(missing.is_empty(), "{missing:?}");
    }
}
