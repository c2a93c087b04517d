//! The release's YAML skill configs (`config/<task>.yaml`): `motions:` maps each skill to a list
//! of clips with a file (relative to the YAML's folder), an RSI skipped range and a weight.
//!
//! Parsed with `yaml-rust2` (pure Rust, maintained, no unsafe C translation) into a small typed
//! structure by hand, so that every mistake is reported with the file, the skill, the entry and
//! the field. `serde_yaml` is unmaintained; the structure is too small to need serde here.

use std::path::{Path, PathBuf};

use yaml_rust2::{Yaml, YamlLoader};

/// One clip entry of a skill.
#[derive(Debug, Clone, PartialEq)]
pub struct ClipEntry {
    /// The clip file, resolved against the YAML's folder.
    pub file: PathBuf,
    /// Data-frame range `[lo, hi]` in which RSI must not start (empty in the YAML → `None`).
    pub rsi_skipped_range: Option<(f32, f32)>,
    /// Sampling weight of the clip (per clip, independent of its length).
    pub weight: f32,
}

/// One skill: its name and clips, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillEntry {
    /// Skill name (`loco`, `pickUp`, `sitDown`, …).
    pub name: String,
    /// The skill's clips.
    pub clips: Vec<ClipEntry>,
}

/// A parsed skill config.
#[derive(Debug, Clone, PartialEq)]
pub struct SkillConfig {
    /// The YAML file it was read from.
    pub path: PathBuf,
    /// Skills in file order.
    pub skills: Vec<SkillEntry>,
}

/// Why a skill config could not be used; always names the file and the place.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {place}: {reason}")]
pub struct SkillConfigError {
    /// The YAML file.
    pub path: PathBuf,
    /// Where in the file (`motions.loco[3].weight`, …).
    pub place: String,
    /// What was expected.
    pub reason: String,
}

impl SkillConfig {
    /// Reads and validates a skill YAML file.
    pub fn read(path: &Path) -> Result<Self, SkillConfigError> {
        let err = |place: &str, reason: String| SkillConfigError {
            path: path.to_path_buf(),
            place: place.into(),
            reason,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err("file", e.to_string()))?;
        let base = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, base)
            .map_err(|(place, reason)| err(&place, reason))
            .map(|skills| Self { path: path.to_path_buf(), skills })
    }

    /// Parses YAML text; clip files are resolved against `base`. The error is (place, reason).
    pub fn parse(text: &str, base: &Path) -> Result<Vec<SkillEntry>, (String, String)> {
        let docs = YamlLoader::load_from_str(text).map_err(|e| ("YAML".to_owned(), e.to_string()))?;
        let doc = docs.first().ok_or(("YAML".to_owned(), "empty document".to_owned()))?;
        let motions = &doc["motions"];
        let Yaml::Hash(map) = motions else {
            return Err(("motions".into(), "expected a mapping from skill name to a list of clips".into()));
        };
        let mut skills = Vec::new();
        for (k, v) in map {
            let Yaml::String(name) = k else {
                return Err(("motions".into(), format!("skill name {k:?} is not a string")));
            };
            let Yaml::Array(items) = v else {
                return Err((format!("motions.{name}"), "expected a list of clips".into()));
            };
            let clips = items
                .iter()
                .enumerate()
                .map(|(i, item)| {
                    parse_clip(item, base).map_err(|(f, r)| (format!("motions.{name}[{i}]{f}"), r))
                })
                .collect::<Result<Vec<_>, _>>()?;
            skills.push(SkillEntry { name: name.clone(), clips });
        }
        Ok(skills)
    }

    /// The skill called `name`.
    pub fn skill(&self, name: &str) -> Option<&SkillEntry> {
        self.skills.iter().find(|s| s.name == name)
    }
}

fn number(y: &Yaml) -> Option<f64> {
    match y {
        Yaml::Real(_) => y.as_f64(),
        Yaml::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

fn parse_clip(item: &Yaml, base: &Path) -> Result<ClipEntry, (String, String)> {
    let Yaml::String(file) = &item["file"] else {
        return Err((".file".into(), "missing or not a string".into()));
    };
    let weight = match &item["weight"] {
        Yaml::BadValue => 1.0,
        w => number(w).ok_or((".weight".to_owned(), format!("{w:?} is not a number")))?,
    };
    if !(weight.is_finite() && weight >= 0.0) {
        return Err((".weight".into(), format!("{weight} is not a finite non-negative number")));
    }
    let range = match &item["rsi_skipped_range"] {
        Yaml::BadValue | Yaml::Null => None,
        Yaml::Array(a) if a.is_empty() => None,
        Yaml::Array(a) => match (a.len(), a.first().and_then(number), a.get(1).and_then(number)) {
            (2, Some(lo), Some(hi)) if lo <= hi => Some((lo as f32, hi as f32)),
            _ => {
                return Err((
                    ".rsi_skipped_range".into(),
                    format!("{a:?} is not [] or [lo, hi] with lo ≤ hi"),
                ));
            }
        },
        other => return Err((".rsi_skipped_range".into(), format!("{other:?} is not a list"))),
    };
    Ok(ClipEntry { file: base.join(file), rsi_skipped_range: range, weight: weight as f32 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_ranges_weights_and_resolves_files() {
        let text = "motions:\n  lieDown:\n    - file: ../d/a.pt\n      rsi_skipped_range: [320, 10000]\n      weight: 2.0\n  loco:\n    - file: ../d/b.pt\n      rsi_skipped_range: []\n      weight: 1\n";
        let skills = SkillConfig::parse(text, Path::new("/cfg")).expect("parses");
        assert_eq!(skills.len(), 2);
        assert_eq!(skills[0].name, "lieDown");
        assert_eq!(skills[0].clips[0].file, PathBuf::from("/cfg/../d/a.pt"));
        assert_eq!(skills[0].clips[0].rsi_skipped_range, Some((320.0, 10000.0)));
        assert_eq!(skills[0].clips[0].weight, 2.0);
        assert_eq!(skills[1].clips[0].rsi_skipped_range, None);
        assert_eq!(skills[1].clips[0].weight, 1.0);
    }

    #[test]
    fn bad_fields_are_named() {
        let text = "motions:\n  loco:\n    - file: a.pt\n      weight: heavy\n";
        let (place, reason) = SkillConfig::parse(text, Path::new(".")).unwrap_err();
        assert_eq!(place, "motions.loco[0].weight");
        assert!(reason.contains("heavy"), "{reason}");
        let text = "motions:\n  loco:\n    - file: a.pt\n      rsi_skipped_range: [5]\n";
        let (place, _) = SkillConfig::parse(text, Path::new(".")).unwrap_err();
        assert_eq!(place, "motions.loco[0].rsi_skipped_range");
    }

    #[test]
    fn every_released_config_parses_and_its_files_exist() {
        let assets = physhsi_assets::assets_or_skip!();
        let mut n = 0;
        for task in ["carrybox", "sitdown", "liedown", "standup", "styleloco_dinosaur", "styleloco_highknee"]
        {
            let cfg = SkillConfig::read(&assets.skill_config(task)).expect("config parses");
            for clip in cfg.skills.iter().flat_map(|s| &s.clips) {
                assert!(clip.file.is_file(), "{}", clip.file.display());
                n += 1;
            }
        }
        // 3+2+3+11 carrybox, 4+11 sitdown, 6+11 liedown, 2+11 standup, 3 + 3 styleloco.
        assert_eq!(n, 19 + 15 + 17 + 13 + 3 + 3);
    }
}
