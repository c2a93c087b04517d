//! Layered TOML configuration: profile defaults, then a config file, then `--set` overrides.
//!
//! Every configurable part of the framework (simulator, randomization, learner, task) owns a
//! serde struct with defaults for each [`Profile`]. The run's effective config is built as one
//! TOML table: the defaults of the chosen profile, with the user's file merged on top and then
//! each `--set key.path=value`, by the one layering rule of [`physhsi_profile::layering`] (strict:
//! unknown keys and wrong types are errors that name the key; a table naming another variant
//! replaces the default whole). The merged table is what gets printed, written into checkpoints and
//! deserialized by the owners.

use crate::profile::Profile;
pub use physhsi_profile::layering::{LayerError, merge_strict};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Why a configuration could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The config file could not be read.
    #[error("cannot read config file {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The config file is not valid TOML.
    #[error("config file {path} is not valid TOML: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A layer does not fit the one below it (unknown key, wrong type).
    #[error(transparent)]
    Layer(#[from] LayerError),
    /// A `--set` expression that is not `key.path=value`.
    #[error("bad --set `{expr}`: {why} (expected `key.path=value`, e.g. `learn.ppo.learning_rate=3e-4`)")]
    BadSet {
        /// The expression as given.
        expr: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// The merged table does not deserialize into its owner's struct.
    #[error("config section `{section}` is invalid: {message}")]
    Invalid {
        /// The section (e.g. `sim`).
        section: String,
        /// The deserializer's message.
        message: String,
    },
    /// The profile named in the file or on the command line is unknown.
    #[error(transparent)]
    Profile(#[from] crate::profile::UnknownProfile),
    /// A layer names a key both where it used to be and where it is now ([`MOVED_KEYS`]).
    #[error("{layer}: `{old}` and `{new}` are the same setting (it moved to `{new}`): keep only `{new}`")]
    MovedTwice {
        /// The file, or `--set`.
        layer: String,
        /// The old dotted key.
        old: &'static str,
        /// The new dotted key.
        new: &'static str,
    },
}

/// Keys that moved to another section, as (old dotted key, new dotted key). A layer (a config
/// file, a `--set`, the config stored beside a trained policy) that still names the old key is
/// read as naming the new one, with a warning, so older files keep loading.
pub const MOVED_KEYS: &[(&str, &str)] = &[
    ("env.history_length", "observation.history_length"),
    ("env.reset_history", "observation.reset_history"),
    ("env.critic_lin_vel_scale", "observation.critic_lin_vel_scale"),
    ("env.proprio", "observation.proprio"),
];

/// Moves each key of [`MOVED_KEYS`] that `layer` names to its new place, with a warning that
/// names `source`; an error when the layer names both places. Returns the old keys it moved.
pub fn migrate_moved_keys(layer: &mut Table, source: &str) -> Result<Vec<&'static str>, ConfigError> {
    let mut moved = Vec::new();
    for &(old, new) in MOVED_KEYS {
        let Some(value) = take_dotted(layer, old) else { continue };
        if !insert_dotted(layer, new, value) {
            return Err(ConfigError::MovedTwice { layer: source.to_string(), old, new });
        }
        tracing::warn!(%source, old, new, "config key moved; the old name still works, rename it");
        moved.push(old);
    }
    Ok(moved)
}

/// Removes and returns the value at a dotted key, if the table has it.
fn take_dotted(table: &mut Table, key: &str) -> Option<Value> {
    let (parents, last) = match key.rsplit_once('.') {
        Some((p, l)) => (p.split('.').collect::<Vec<_>>(), l),
        None => (Vec::new(), key),
    };
    let mut t = table;
    for p in parents {
        t = t.get_mut(p)?.as_table_mut()?;
    }
    t.remove(last)
}

/// Puts `value` at a dotted key, creating the tables above it; `false` (and nothing changed
/// at the key) when the key is already there or a value above it is not a table.
fn insert_dotted(table: &mut Table, key: &str, value: Value) -> bool {
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().unwrap_or_default();
    let mut t = table;
    for p in parts {
        let Some(next) = t.entry(p).or_insert_with(|| Value::Table(Table::new())).as_table_mut() else {
            return false;
        };
        t = next;
    }
    if t.contains_key(last) {
        return false;
    }
    t.insert(last.to_string(), value);
    true
}

/// Checks that `[lo, hi]` at config key `key` is an ordered finite range within `[min, max]`.
pub fn check_range(key: &str, [lo, hi]: [f32; 2], min: f32, max: f32) -> anyhow::Result<()> {
    if !(lo.is_finite() && hi.is_finite() && min <= lo && lo <= hi && hi <= max) {
        anyhow::bail!("{key} = [{lo}, {hi}]: expected [lo, hi] with {min} ≤ lo ≤ hi ≤ {max}");
    }
    Ok(())
}

/// Checks that each `(key, value)` is a finite number ≥ 0, naming the first that is not.
pub fn check_non_negative<'a>(values: impl IntoIterator<Item = (&'a str, f32)>) -> anyhow::Result<()> {
    for (key, v) in values {
        if !(v.is_finite() && v >= 0.0) {
            anyhow::bail!("{key} = {v}: expected a finite number ≥ 0");
        }
    }
    Ok(())
}

/// Checks that each `(key, value)` is a finite number > 0, naming the first that is not.
pub fn check_positive<'a>(values: impl IntoIterator<Item = (&'a str, f32)>) -> anyhow::Result<()> {
    for (key, v) in values {
        if !(v.is_finite() && v > 0.0) {
            anyhow::bail!("{key} = {v}: expected a finite number > 0");
        }
    }
    Ok(())
}

/// Parses one `--set key.path=value` expression. The value is read as a TOML value
/// (`3`, `0.5`, `true`, `[1, 2]`, `"text"`); anything that is not valid TOML is taken as a string.
pub fn parse_set(expr: &str) -> Result<(String, Value), ConfigError> {
    let bad = |why| ConfigError::BadSet { expr: expr.to_string(), why };
    let (key, raw) = expr.split_once('=').ok_or_else(|| bad("no `=`"))?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|part| part.trim().is_empty()) {
        return Err(bad("empty key or key segment"));
    }
    let raw = raw.trim();
    let value = format!("v = {raw}")
        .parse::<Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| Value::String(raw.to_string()));
    Ok((key.to_string(), value))
}

/// Turns a dotted key and value into a nested table (`a.b=1` → `{a = {b = 1}}`).
pub fn nest(key: &str, value: Value) -> Table {
    let mut parts: Vec<&str> = key.split('.').map(str::trim).collect();
    let last = parts.pop().unwrap_or_default();
    let mut table = Table::new();
    table.insert(last.to_string(), value);
    for part in parts.into_iter().rev() {
        let mut outer = Table::new();
        outer.insert(part.to_string(), Value::Table(table));
        table = outer;
    }
    table
}

/// Reads and parses a TOML config file.
pub fn read_file(path: &Path) -> Result<Table, ConfigError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| ConfigError::Read { path: path.to_path_buf(), source })?;
    text.parse::<Table>().map_err(|e| ConfigError::Parse { path: path.to_path_buf(), message: e.to_string() })
}

/// The profile requested by a config file's top-level `profile` key and the `--set profile=…`
/// overrides (the last one wins), falling back to `fallback`.
pub fn requested_profile(
    file: Option<&Table>,
    sets: &[(String, Value)],
    fallback: Profile,
) -> Result<Profile, ConfigError> {
    let mut profile = fallback;
    if let Some(Value::String(name)) = file.and_then(|t| t.get("profile")) {
        profile = name.parse()?;
    }
    for (key, value) in sets {
        if key == "profile" {
            match value {
                Value::String(name) => profile = name.parse()?,
                other => return Err(crate::profile::UnknownProfile(other.to_string()).into()),
            }
        }
    }
    Ok(profile)
}

/// Converts any serializable defaults struct into a TOML table.
pub fn to_table<T: serde::Serialize>(section: &str, value: &T) -> Result<Table, ConfigError> {
    Table::try_from(value)
        .map_err(|e| ConfigError::Invalid { section: section.to_string(), message: e.to_string() })
}

/// Deserializes one section of the merged table into its owner's struct.
pub fn section<T: serde::de::DeserializeOwned>(table: &Table, name: &str) -> Result<T, ConfigError> {
    let value = table.get(name).cloned().unwrap_or_else(|| Value::Table(Table::new()));
    value.try_into().map_err(|e: toml::de::Error| ConfigError::Invalid {
        section: name.to_string(),
        message: e.to_string(),
    })
}

/// Builds the effective table: `defaults`, then the file (if any), then every `--set`, each
/// layer read with [`MOVED_KEYS`] at their new places.
pub fn layered(
    defaults: Table,
    file: Option<(&Path, &Table)>,
    sets: &[(String, Value)],
) -> Result<Table, ConfigError> {
    let mut table = defaults;
    if let Some((path, file_table)) = file {
        let source = path.display().to_string();
        let mut layer = file_table.clone();
        migrate_moved_keys(&mut layer, &source)?;
        merge_strict(&mut table, &layer, "", &source)?;
    }
    for (key, value) in sets {
        let mut layer = nest(key, value.clone());
        migrate_moved_keys(&mut layer, "--set")?;
        merge_strict(&mut table, &layer, "", "--set")?;
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_out_of_order_or_bounds_are_named() {
        check_range("task.x", [0.2, 0.5], 0.0, 1.0).unwrap();
        let e = check_range("task.x", [0.5, 0.2], 0.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("task.x = [0.5, 0.2]"), "{e}");
        assert!(check_range("task.x", [0.0, 1.5], 0.0, 1.0).is_err());
        assert!(check_range("task.x", [f32::NAN, 0.5], 0.0, 1.0).is_err());
    }

    #[test]
    fn negative_or_zero_values_are_named() {
        check_non_negative([("a.b", 0.0), ("a.c", 2.0)]).unwrap();
        let e = check_non_negative([("a.b", 0.0), ("a.c", -1.0)]).unwrap_err().to_string();
        assert!(e.contains("a.c = -1"), "{e}");
        assert!(check_non_negative([("a.b", f32::INFINITY)]).is_err());
        check_positive([("a.b", 0.5)]).unwrap();
        let e = check_positive([("a.b", 0.0)]).unwrap_err().to_string();
        assert!(e.contains("a.b = 0") && e.contains("> 0"), "{e}");
    }

    fn defaults() -> Table {
        r#"
            profile = "paper"
            seed = 1
            [learn]
            learning_rate = 0.001
            epochs = 5
            [learn.ppo]
            clip = 0.2
            [task.extra]
        "#
        .parse()
        .unwrap()
    }

    #[test]
    fn set_overrides_nested_keys_and_coerces_integers_to_floats() {
        let sets = vec![parse_set("learn.ppo.clip=1").unwrap(), parse_set("learn.epochs = 3").unwrap()];
        let t = layered(defaults(), None, &sets).unwrap();
        assert_eq!(t["learn"]["ppo"]["clip"].as_float(), Some(1.0));
        assert_eq!(t["learn"]["epochs"].as_integer(), Some(3));
    }

    #[test]
    fn unknown_keys_are_named_with_the_known_ones() {
        let err = layered(defaults(), None, &[parse_set("learn.learnig_rate=0.1").unwrap()])
            .unwrap_err()
            .to_string();
        assert!(err.contains("learn.learnig_rate"), "{err}");
        assert!(err.contains("learning_rate"), "{err}");
        assert!(err.contains("--set"), "{err}");
    }

    #[test]
    fn wrong_types_name_the_expected_type() {
        let err =
            layered(defaults(), None, &[parse_set("learn.epochs=fast").unwrap()]).unwrap_err().to_string();
        assert!(
            err.contains("learn.epochs") && err.contains("expected integer") && err.contains("string"),
            "{err}"
        );
    }

    #[test]
    fn file_layer_names_the_file_in_errors() {
        let file: Table = "[learn]\nbatch = 3\n".parse().unwrap();
        let err = layered(defaults(), Some((Path::new("my.toml"), &file)), &[]).unwrap_err().to_string();
        assert!(err.contains("my.toml") && err.contains("learn.batch"), "{err}");
    }

    #[test]
    fn open_tables_accept_any_key() {
        let t = layered(defaults(), None, &[parse_set("task.extra.anything=[1, 2]").unwrap()]).unwrap();
        assert_eq!(t["task"]["extra"]["anything"].as_array().map(Vec::len), Some(2));
    }

    fn with_observation() -> Table {
        let mut t = defaults();
        let obs: Table =
            "history_length = 5\n[proprio]\nang_vel_scale = 0.25\n[proprio.noise]\nenabled = true\n"
                .parse()
                .unwrap();
        t.insert("observation".into(), Value::Table(obs));
        t.insert("env".into(), Value::Table("num_envs = 64\n".parse().unwrap()));
        t
    }

    #[test]
    fn keys_that_moved_to_observation_are_read_at_their_new_place() {
        let file: Table = "[env]\nhistory_length = 6\nnum_envs = 8\n[env.proprio.noise]\nenabled = false\n"
            .parse()
            .unwrap();
        let sets = vec![parse_set("env.proprio.ang_vel_scale=0.5").unwrap()];
        let t = layered(with_observation(), Some((Path::new("old.toml"), &file)), &sets).unwrap();
        let obs = &t["observation"];
        assert_eq!(obs["history_length"].as_integer(), Some(6));
        assert_eq!(obs["proprio"]["noise"]["enabled"].as_bool(), Some(false));
        assert_eq!(obs["proprio"]["ang_vel_scale"].as_float(), Some(0.5));
        assert_eq!(t["env"]["num_envs"].as_integer(), Some(8));
        assert!(t["env"].get("history_length").is_none() && t["env"].get("proprio").is_none(), "{t}");
    }

    #[test]
    fn a_layer_naming_a_moved_key_at_both_places_is_refused() {
        let file: Table = "[env]\nhistory_length = 6\n[observation]\nhistory_length = 4\n".parse().unwrap();
        let err =
            layered(with_observation(), Some((Path::new("both.toml"), &file)), &[]).unwrap_err().to_string();
        assert!(
            err.contains("both.toml")
                && err.contains("env.history_length")
                && err.contains("observation.history_length"),
            "{err}"
        );
        let mut only_new: Table = "[observation]\nhistory_length = 4\n".parse().unwrap();
        assert!(migrate_moved_keys(&mut only_new, "x").unwrap().is_empty());
    }

    #[test]
    fn bad_set_expressions_are_rejected() {
        assert!(parse_set("nokey").is_err());
        assert!(parse_set("=3").is_err());
        assert!(parse_set("a..b=3").is_err());
        assert_eq!(parse_set("a=hello").unwrap().1, Value::String("hello".into()));
    }

    #[test]
    fn profile_is_taken_from_file_then_sets() {
        let file: Table = "profile = \"official\"\n".parse().unwrap();
        assert_eq!(requested_profile(Some(&file), &[], Profile::Paper).unwrap(), Profile::Official);
        let sets = vec![parse_set("profile=paper").unwrap()];
        assert_eq!(requested_profile(Some(&file), &sets, Profile::Official).unwrap(), Profile::Paper);
        assert!(requested_profile(None, &[parse_set("profile=fancy").unwrap()], Profile::Paper).is_err());
    }
}
