//! Locating the shared data that the project reads at run time but never commits.
//!
//! The G1 URDF and meshes, the released motion dataset and the skill configs live outside the
//! repository, under the folder named by the environment variable `PHYSHSI_ASSETS` (default
//! `../shared`). This crate resolves that folder once, names every well-known path inside it, and
//! gives tests one rule for missing data: print a notice and skip, unless
//! `PHYSHSI_REQUIRE_ASSETS=1` (set by `.ci/run`), in which case the test fails.

mod check;
pub mod joints;
mod python;

pub use check::{Expected, SKILL_CONFIGS, STABLE_POSES};
pub use python::python_module_for_test;

use std::path::{Path, PathBuf};

/// Environment variable naming the shared data folder.
pub const ASSETS_ENV: &str = "PHYSHSI_ASSETS";
/// Environment variable that turns a missing data folder from a skip into a failure.
pub const REQUIRE_ENV: &str = "PHYSHSI_REQUIRE_ASSETS";
/// Default data folder, relative to the working directory (the repository root).
pub const DEFAULT_ASSETS: &str = "../shared";

/// Why the shared data could not be used.
#[derive(Debug, thiserror::Error)]
pub enum AssetsError {
    /// The data folder (or a file that must be inside it) does not exist.
    #[error(
        "shared data not found: {path} does not exist ({what}); set {ASSETS_ENV} to the folder that holds assets/g1 and data/physhsi"
    )]
    Missing {
        /// The path that was looked for.
        path: PathBuf,
        /// What that path should hold.
        what: &'static str,
    },
}

/// The shared data folder and the well-known paths inside it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Assets {
    root: PathBuf,
}

impl Assets {
    /// Resolves the data folder: `$PHYSHSI_ASSETS` if set, else `../shared`. A relative path is
    /// taken from the working directory, else from this workspace's root (so tests, which run
    /// inside their crate's folder, find the same data as the binary run from the repository root).
    pub fn locate() -> Result<Self, AssetsError> {
        let requested = match std::env::var_os(ASSETS_ENV) {
            Some(dir) if !dir.is_empty() => PathBuf::from(dir),
            _ => PathBuf::from(DEFAULT_ASSETS),
        };
        // A relative path is tried from the working directory first, then from the workspace
        // root (tests run inside their crate's folder, the binary usually from the root).
        let mut candidates = vec![requested.clone()];
        if requested.is_relative() {
            candidates.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(&requested));
        }
        for dir in &candidates {
            if dir.join("assets").is_dir() || dir.join("data").is_dir() {
                return Ok(Self::at(dir));
            }
        }
        Err(AssetsError::Missing { path: candidates[0].clone(), what: "the shared data folder" })
    }

    /// Uses `root` as the data folder without checking it.
    pub fn at(root: impl Into<PathBuf>) -> Self {
        let root: PathBuf = root.into();
        let root = root.canonicalize().unwrap_or(root);
        Self { root }
    }

    /// The data folder itself.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// `assets/g1/urdf/g1_29dof.urdf`: the 29-DoF G1 description.
    pub fn g1_urdf(&self) -> PathBuf {
        self.root.join("assets/g1/urdf/g1_29dof.urdf")
    }

    /// `assets/g1/meshes`: the STL meshes the URDF refers to.
    pub fn g1_mesh_dir(&self) -> PathBuf {
        self.root.join("assets/g1/meshes")
    }

    /// `data/physhsi`: the released motion data (configs and dataset).
    pub fn motion_data_dir(&self) -> PathBuf {
        self.root.join("data/physhsi")
    }

    /// `data/physhsi/dataset`: the `.pt` motion clips.
    pub fn dataset_dir(&self) -> PathBuf {
        self.motion_data_dir().join("dataset")
    }

    /// `data/physhsi/config`: the per-task skill YAML files and `joint_id.txt`.
    pub fn config_dir(&self) -> PathBuf {
        self.motion_data_dir().join("config")
    }

    /// `data/physhsi/config/<task>.yaml`: the skill config of one released task.
    pub fn skill_config(&self, task: &str) -> PathBuf {
        self.config_dir().join(format!("{task}.yaml"))
    }

    /// `data/physhsi/config/joint_id.txt`: the joint order.
    pub fn joint_id_file(&self) -> PathBuf {
        self.config_dir().join("joint_id.txt")
    }

    /// `data/physhsi/dataset/stable_sit_pos`: the 136 stable sitting poses.
    pub fn stable_sit_dir(&self) -> PathBuf {
        self.dataset_dir().join("stable_sit_pos")
    }

    /// Returns `path` if it exists, else an error saying what it should have held.
    pub fn require(&self, path: PathBuf, what: &'static str) -> Result<PathBuf, AssetsError> {
        if path.exists() { Ok(path) } else { Err(AssetsError::Missing { path, what }) }
    }
}

/// Whether the environment demands the data (`PHYSHSI_REQUIRE_ASSETS=1`).
pub fn assets_required() -> bool {
    matches!(std::env::var(REQUIRE_ENV).as_deref(), Ok("1") | Ok("true"))
}

/// The test rule for shared data: `Some(assets)` when the data folder is there; otherwise a
/// notice on stderr and `None` (the caller skips), or a panic that fails the test when
/// `PHYSHSI_REQUIRE_ASSETS=1`.
pub fn for_test(test: &str) -> Option<Assets> {
    match Assets::locate() {
        Ok(assets) => Some(assets),
        Err(err) if assets_required() => {
            panic!("{test}: {err} ({REQUIRE_ENV}=1, so missing data fails the test)")
        }
        Err(err) => {
            eprintln!("NOTICE: skipping {test}: {err}");
            None
        }
    }
}

/// Returns the [`Assets`] for a test, or returns from the test (skipping it) when the data is
/// absent and not required. See [`for_test`].
#[macro_export]
macro_rules! assets_or_skip {
    () => {
        match $crate::for_test(module_path!()) {
            Some(assets) => assets,
            None => return,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_are_under_the_root() {
        let a = Assets::at("/nonexistent/shared");
        assert_eq!(a.g1_urdf(), PathBuf::from("/nonexistent/shared/assets/g1/urdf/g1_29dof.urdf"));
        assert_eq!(
            a.skill_config("sitdown"),
            PathBuf::from("/nonexistent/shared/data/physhsi/config/sitdown.yaml")
        );
    }

    #[test]
    fn require_names_the_missing_path() {
        let a = Assets::at("/nonexistent/shared");
        let err = a.require(a.g1_urdf(), "the G1 URDF").unwrap_err().to_string();
        assert!(err.contains("g1_29dof.urdf"), "{err}");
        assert!(err.contains("the G1 URDF"), "{err}");
    }

    #[test]
    fn shared_data_is_found_when_present() {
        let assets = crate::assets_or_skip!();
        assert!(assets.joint_id_file().is_file(), "{:?}", assets.joint_id_file());
    }
}
