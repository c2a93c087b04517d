//! Styles as data: a style is a folder with a `style.toml` (its name, description, command
//! ranges and clip list) and, for a user's own style, the clips themselves. Adding a style needs
//! no code: `--set task.style_dir=<folder>` trains on it. The two styles of the released
//! dataset are built in (their `style.toml` files, whose clips live in the assets folder).
//!
//! A clip's `file` is relative to the style's folder, or, written `assets:<path>`, to the
//! assets folder (`PHYSHSI_ASSETS`).

use physhsi_core::config::check_range;
use physhsi_core::motion::skills::{ClipEntry, SkillConfig, SkillEntry};
pub use physhsi_core::task::kit::random::Range;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The skill name the style's clips are loaded as (the release's styleloco skill).
pub const STYLE_SKILL: &str = "loco";

/// The prefix of a clip path relative to the assets folder.
const ASSETS_PREFIX: &str = "assets:";

/// The built-in styles: name and `style.toml` text.
pub const BUILT_IN: [(&str, &str); 2] = [
    ("dinosaur", include_str!("../styles/dinosaur/style.toml")),
    ("highknee", include_str!("../styles/highknee/style.toml")),
];

/// One clip of a style.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StyleClip {
    /// The clip file (`.pt` of the release or a canonical `.clip.npz`), relative to the style
    /// folder or `assets:<path>`.
    pub file: String,
    /// Sampling weight for reference-state starts and discriminator windows.
    pub weight: f32,
}

/// A style, as its `style.toml` describes it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Style {
    /// The style's name.
    pub name: String,
    /// One line about it.
    pub description: String,
    /// Range of the forward velocity command v_x (m/s).
    pub lin_vel_x: Range,
    /// Range of the lateral velocity command v_y (m/s).
    pub lin_vel_y: Range,
    /// Range of the yaw-rate command ω_z (rad/s).
    pub ang_vel_z: Range,
    /// The clips.
    pub clips: Vec<StyleClip>,
}

/// A style and the folder its relative clip paths start from.
#[derive(Debug, Clone, PartialEq)]
pub struct LocatedStyle {
    /// The style.
    pub style: Style,
    /// Where its `style.toml` is (`None` for a built-in style).
    pub folder: Option<PathBuf>,
}

impl Style {
    /// Parses `style.toml` text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> anyhow::Result<Self> {
        let style: Style = toml::from_str(text).map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
        style.validate(source)?;
        Ok(style)
    }

    fn validate(&self, source: &str) -> anyhow::Result<()> {
        anyhow::ensure!(!self.name.trim().is_empty(), "{source}: name: expected a non-empty style name");
        for (key, r) in
            [("lin_vel_x", self.lin_vel_x), ("lin_vel_y", self.lin_vel_y), ("ang_vel_z", self.ang_vel_z)]
        {
            check_range(&format!("{source}: {key}"), r, -10.0, 10.0)?;
        }
        anyhow::ensure!(!self.clips.is_empty(), "{source}: clips: expected at least one [[clips]] entry");
        for (i, c) in self.clips.iter().enumerate() {
            anyhow::ensure!(
                c.weight.is_finite() && c.weight > 0.0,
                "{source}: clips[{i}].weight = {}: expected a finite number > 0",
                c.weight
            );
            anyhow::ensure!(!c.file.trim().is_empty(), "{source}: clips[{i}].file: expected a file name");
        }
        Ok(())
    }

    /// The built-in style `name`.
    pub fn built_in(name: &str) -> anyhow::Result<Self> {
        let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            let names: Vec<&str> = BUILT_IN.iter().map(|(n, _)| *n).collect();
            anyhow::anyhow!(
                "task.style = {name:?}: no such built-in style (built in: {names:?}; a style of your own is a folder with a style.toml: --set task.style_dir=<folder>)"
            )
        })?;
        Self::parse(text, &format!("built-in style {name}"))
    }

    /// The style described by `<folder>/style.toml`.
    pub fn read_folder(folder: &Path) -> anyhow::Result<Self> {
        let file = folder.join("style.toml");
        let text = std::fs::read_to_string(&file)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the style file: {e}", file.display()))?;
        Self::parse(&text, &file.display().to_string())
    }
}

impl LocatedStyle {
    /// The style a run asks for: the folder `style_dir` when it is set, else the built-in
    /// style `name`.
    pub fn choose(name: &str, style_dir: &str) -> anyhow::Result<Self> {
        if style_dir.is_empty() {
            return Ok(Self { style: Style::built_in(name)?, folder: None });
        }
        let folder = PathBuf::from(style_dir);
        Ok(Self { style: Style::read_folder(&folder)?, folder: Some(folder) })
    }

    /// Where clip `file` is: under the assets folder for `assets:<path>`, else under the
    /// style's folder (an error for a built-in style, whose clips are all in the assets).
    pub fn clip_path(&self, file: &str, assets_root: &Path) -> anyhow::Result<PathBuf> {
        if let Some(rest) = file.strip_prefix(ASSETS_PREFIX) {
            return Ok(assets_root.join(rest));
        }
        match &self.folder {
            Some(folder) => Ok(folder.join(file)),
            None => anyhow::bail!(
                "style {}: clip {file:?} has no folder to be relative to (built-in styles name their clips assets:<path>)",
                self.style.name
            ),
        }
    }

    /// The style's clips as a one-skill motion config ([`STYLE_SKILL`]), every file checked
    /// to exist.
    pub fn skill_config(&self, assets_root: &Path) -> anyhow::Result<SkillConfig> {
        let mut clips = Vec::new();
        for (i, c) in self.style.clips.iter().enumerate() {
            let file = self.clip_path(&c.file, assets_root)?;
            anyhow::ensure!(
                file.is_file(),
                "style {}: clips[{i}].file = {:?}: {} does not exist",
                self.style.name,
                c.file,
                file.display()
            );
            clips.push(ClipEntry { file, rsi_skipped_range: None, weight: c.weight });
        }
        let path = self.folder.as_ref().map_or_else(
            || PathBuf::from(format!("<built-in style {}>", self.style.name)),
            |f| f.join("style.toml"),
        );
        Ok(SkillConfig { path, skills: vec![SkillEntry { name: STYLE_SKILL.into(), clips }] })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_styles_carry_the_release_command_ranges() {
        let d = Style::built_in("dinosaur").unwrap();
        assert_eq!((d.lin_vel_x, d.lin_vel_y, d.ang_vel_z), ([-0.8, 0.8], [-0.8, 0.8], [-0.5, 0.5]));
        assert_eq!(d.clips.len(), 3);
        let h = Style::built_in("highknee").unwrap();
        assert_eq!((h.lin_vel_x, h.ang_vel_z), ([-0.6, 0.6], [-0.5, 0.5]));
        assert!(h.clips.iter().all(|c| c.file.starts_with("assets:") && c.file.contains("HighKnees")));
    }

    #[test]
    fn an_unknown_style_names_the_built_in_ones_and_the_folder_key() {
        let e = Style::built_in("moonwalk").unwrap_err().to_string();
        assert!(e.contains("moonwalk") && e.contains("dinosaur") && e.contains("task.style_dir"), "{e}");
    }

    #[test]
    fn bad_style_files_name_the_file_and_the_field() {
        let ok = "name = \"x\"\ndescription = \"d\"\nlin_vel_x = [-1.0, 1.0]\nlin_vel_y = [-1.0, 1.0]\nang_vel_z = [-0.5, 0.5]\n[[clips]]\nfile = \"a.pt\"\nweight = 1.0\n";
        Style::parse(ok, "s.toml").unwrap();
        let e = Style::parse(&ok.replace("[-1.0, 1.0]\nlin_vel_y", "[1.0, -1.0]\nlin_vel_y"), "s.toml")
            .unwrap_err();
        assert!(e.to_string().contains("s.toml: lin_vel_x"), "{e}");
        let e = Style::parse(&ok.replace("weight = 1.0", "weight = 0.0"), "s.toml").unwrap_err();
        assert!(e.to_string().contains("clips[0].weight = 0"), "{e}");
        let e = Style::parse(&ok.replace("weight = 1.0", "weight = 1.0\nspeed = 2"), "s.toml").unwrap_err();
        assert!(e.to_string().contains("s.toml") && e.to_string().contains("speed"), "{e}");
        let no_clips = ok.split("[[clips]]").next().unwrap();
        assert!(Style::parse(no_clips, "s.toml").unwrap_err().to_string().contains("clips"));
    }

    #[test]
    fn clip_paths_start_at_the_style_folder_or_the_assets() {
        let dir = tempfile::tempdir().unwrap();
        let text = "name = \"mine\"\ndescription = \"d\"\nlin_vel_x = [-1.0, 1.0]\nlin_vel_y = [-1.0, 1.0]\nang_vel_z = [-0.5, 0.5]\n[[clips]]\nfile = \"walk.clip.npz\"\nweight = 2.0\n";
        std::fs::write(dir.path().join("style.toml"), text).unwrap();
        let s = LocatedStyle::choose("ignored", dir.path().to_str().unwrap()).unwrap();
        assert_eq!(s.style.name, "mine");
        let assets = Path::new("/data");
        assert_eq!(s.clip_path("walk.clip.npz", assets).unwrap(), dir.path().join("walk.clip.npz"));
        assert_eq!(s.clip_path("assets:x/y.pt", assets).unwrap(), assets.join("x/y.pt"));
        let e = s.skill_config(assets).unwrap_err().to_string();
        assert!(e.contains("clips[0].file") && e.contains("does not exist"), "{e}");
        std::fs::write(dir.path().join("walk.clip.npz"), b"").unwrap();
        let cfg = s.skill_config(assets).unwrap();
        assert_eq!(cfg.skills[0].name, STYLE_SKILL);
        assert_eq!(cfg.skills[0].clips[0].weight, 2.0);
        let built_in = LocatedStyle::choose("dinosaur", "").unwrap();
        assert!(built_in.clip_path("walk.pt", assets).is_err());
    }
}
