//! Provenance of a recording, stored as an MCAP metadata record named `provenance`: which tool
//! and version wrote it, the command line, the effective configuration and the run seed.

use std::collections::BTreeMap;

/// The MCAP metadata record name used for [`Provenance`].
pub const PROVENANCE_RECORD: &str = "provenance";

const KEY_TOOL: &str = "tool";
const KEY_VERSION: &str = "version";
const KEY_COMMAND: &str = "command";
const KEY_SEED: &str = "seed";
const KEY_CONFIG: &str = "config";
const RESERVED: [&str; 5] = [KEY_TOOL, KEY_VERSION, KEY_COMMAND, KEY_SEED, KEY_CONFIG];

/// Where a recording came from.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Provenance {
    /// Program name, e.g. `physhsi`.
    pub tool: String,
    /// Program version, e.g. `0.1.0`.
    pub version: String,
    /// The command line that produced the file.
    pub command: String,
    /// The run seed, when the run has one.
    pub seed: Option<u64>,
    /// The effective configuration (TOML text with every default filled in).
    pub config: String,
    /// Further key/value pairs (task name, checkpoint, git revision, …).
    pub extra: BTreeMap<String, String>,
}

/// Why a metadata map is not a valid provenance record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ProvenanceError(pub String);

impl Provenance {
    /// The metadata entries; fails when an `extra` key collides with a named field.
    pub(crate) fn to_entries(&self) -> Result<BTreeMap<String, String>, ProvenanceError> {
        if let Some(key) = self.extra.keys().find(|k| RESERVED.contains(&k.as_str())) {
            return Err(ProvenanceError(format!(
                "extra key `{key}` collides with a provenance field; rename it"
            )));
        }
        let mut entries = self.extra.clone();
        entries.insert(KEY_TOOL.into(), self.tool.clone());
        entries.insert(KEY_VERSION.into(), self.version.clone());
        entries.insert(KEY_COMMAND.into(), self.command.clone());
        entries.insert(KEY_CONFIG.into(), self.config.clone());
        if let Some(seed) = self.seed {
            entries.insert(KEY_SEED.into(), seed.to_string());
        }
        Ok(entries)
    }

    /// Rebuilds the provenance from metadata entries; `tool` and `version` are required.
    pub(crate) fn from_entries(entries: &BTreeMap<String, String>) -> Result<Self, ProvenanceError> {
        let required = |key: &str| {
            entries.get(key).cloned().ok_or_else(|| ProvenanceError(format!("missing key `{key}`")))
        };
        let seed = match entries.get(KEY_SEED) {
            None => None,
            Some(text) => Some(text.parse::<u64>().map_err(|_| {
                ProvenanceError(format!("key `seed` holds `{text}`; expected an unsigned integer"))
            })?),
        };
        let extra = entries
            .iter()
            .filter(|(k, _)| !RESERVED.contains(&k.as_str()))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        Ok(Provenance {
            tool: required(KEY_TOOL)?,
            version: required(KEY_VERSION)?,
            command: entries.get(KEY_COMMAND).cloned().unwrap_or_default(),
            seed,
            config: entries.get(KEY_CONFIG).cloned().unwrap_or_default(),
            extra,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Provenance {
        Provenance {
            tool: "physhsi".into(),
            version: "0.1.0".into(),
            command: "physhsi run sit_down --mode eval".into(),
            seed: Some(42),
            config: "[ppo]\nlearning_rate = 1e-4\n".into(),
            extra: BTreeMap::from([("task".to_string(), "sit_down".to_string())]),
        }
    }

    #[test]
    fn entries_round_trip() {
        let p = sample();
        let entries = p.to_entries().expect("no collisions");
        assert_eq!(entries["seed"], "42");
        assert_eq!(entries["task"], "sit_down");
        assert_eq!(Provenance::from_entries(&entries), Ok(p));
    }

    #[test]
    fn collisions_and_bad_seeds_are_rejected() {
        let mut p = sample();
        p.extra.insert("seed".into(), "7".into());
        assert!(p.to_entries().is_err());
        let mut entries = sample().to_entries().expect("valid");
        entries.insert("seed".into(), "forty-two".into());
        let err = Provenance::from_entries(&entries).expect_err("bad seed");
        assert!(err.0.contains("forty-two"), "{err:?}");
        entries.remove("tool");
        assert!(Provenance::from_entries(&entries).is_err());
    }
}
