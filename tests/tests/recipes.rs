//! The training recipes in the repository stay runnable: every `models/<task>/train.toml` and
//! every `docs/results/recipes/<task>_*.toml` layers onto its task's defaults without an
//! unknown or mistyped key, its learner settings pass validation, and its task builds the env.
//! A renamed or removed config key fails here instead of in a user's run.

use physhsi_core::Profile;
use physhsi_core::config::parse_set;
use physhsi_core::run::{RunSettings, build_task};
use physhsi_core::task::registered_tasks;
use std::path::{Path, PathBuf};

// Links the task crates so that they register themselves.
use physhsi_task_carry_box as _;
use physhsi_task_lie_down as _;
use physhsi_task_sit_down as _;
use physhsi_task_stand_up as _;
use physhsi_task_stylized_loco as _;

/// Every recipe file and the name of the task it is for.
fn recipes(root: &Path) -> Vec<(String, PathBuf)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(root.join("models")).unwrap().flatten() {
        let file = entry.path().join("train.toml");
        if file.is_file() {
            out.push((entry.file_name().to_string_lossy().into_owned(), file));
        }
    }
    let tasks: Vec<&str> = registered_tasks().iter().map(|t| t.name).collect();
    for entry in std::fs::read_dir(root.join("docs/results/recipes")).unwrap().flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        let task = tasks.iter().find(|t| name.starts_with(&format!("{t}_"))).unwrap_or_else(|| {
            panic!("docs/results/recipes/{name}: its name must start with a registered task ({tasks:?})")
        });
        out.push((task.to_string(), entry.path()));
    }
    out.sort();
    out
}

#[test]
fn every_recipe_builds_its_task() {
    let Some(assets) = physhsi_assets::for_test("every_recipe_builds_its_task") else { return };
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let recipes = recipes(root);
    assert!(recipes.len() >= 3, "the shipped recipe and the two stage recipes: {recipes:?}");
    let one_env = [parse_set("env.num_envs=1").unwrap()];
    for (task, file) in recipes {
        let registration = registered_tasks()
            .into_iter()
            .find(|t| t.name == task)
            .unwrap_or_else(|| panic!("{}: task `{task}` is not linked into this test", file.display()));
        let task = (registration.make)();
        let mut settings = RunSettings::build(task.as_ref(), Profile::Paper, Some(&file), &one_env)
            .unwrap_or_else(|e| panic!("{e}")); // the error names the file
        settings.learn.validate().unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        build_task(task.as_ref(), &mut settings, &assets)
            .unwrap_or_else(|e| panic!("{}: {e:#}", file.display()));
    }
}

/// The configs stored beside trained policies were written before the policy-input settings
/// moved from `[env]` to `[observation]`: such a file (here the shipped sit_down config laid
/// out as it was) must give the very same effective config as the current layout.
#[test]
fn a_config_with_the_observation_keys_still_under_env_loads_unchanged() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    let current = root.join("models/sit_down/config.toml");
    let mut old: toml::Table = std::fs::read_to_string(&current).unwrap().parse().unwrap();
    let observation = old.remove("observation").expect("the shipped config has an [observation] section");
    let env = old.get_mut("env").and_then(|v| v.as_table_mut()).unwrap();
    let moved: Vec<String> = observation.as_table().unwrap().keys().cloned().collect();
    for (key, value) in observation.as_table().unwrap() {
        env.insert(key.clone(), value.clone());
    }
    let dir = tempfile::tempdir().unwrap();
    let old_file = dir.path().join("old_layout.toml");
    std::fs::write(&old_file, toml::to_string(&old).unwrap()).unwrap();

    let registration = registered_tasks().into_iter().find(|t| t.name == "sit_down").unwrap();
    let task = (registration.make)();
    let build = |file: &Path| RunSettings::build(task.as_ref(), Profile::Paper, Some(file), &[]).unwrap();
    let (a, b) = (build(&current), build(&old_file));
    assert_eq!(moved.len(), 4, "history_length, reset_history, critic_lin_vel_scale, proprio: {moved:?}");
    assert_eq!(a.effective, b.effective, "the old layout must read as the new one");
    assert_eq!(b.observation.history_length, 5);
    assert!(b.effective["env"].as_table().unwrap().get("proprio").is_none());
}
