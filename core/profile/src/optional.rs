//! Optional config keys in TOML, which has no null: an unset key is written as the string
//! [`NONE`], so that it appears in the defaults (and in `physhsi config`), and a config file or
//! `--set` may set it (`learn.amp.later_layer_init=1.0`) or unset it
//! (`learn.ppo.value_clip="none"`). The layering ([`crate::layering`]) lets [`NONE`] and a value
//! replace each other.
//!
//! Use on an `Option<T>` field: `#[serde(default, with = "physhsi_profile::optional")]` (the
//! `default` reads configs written before the key existed as unset).

use serde::de::{self, Deserializer};
use serde::{Deserialize, Serialize, Serializer};

/// The TOML value of an unset optional key.
pub const NONE: &str = "none";

/// Writes `None` as [`NONE`] and `Some(v)` as `v`.
pub fn serialize<T: Serialize, S: Serializer>(value: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
    match value {
        Some(v) => v.serialize(s),
        None => s.serialize_str(NONE),
    }
}

/// Reads [`NONE`] as `None` and anything else as `Some` of a `T`.
pub fn deserialize<'de, T: Deserialize<'de>, D: Deserializer<'de>>(d: D) -> Result<Option<T>, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Either<T> {
        Unset(String),
        Set(T),
    }
    match Either::<T>::deserialize(d)? {
        Either::Set(v) => Ok(Some(v)),
        Either::Unset(s) if s == NONE => Ok(None),
        Either::Unset(s) => {
            Err(de::Error::custom(format!("expected a value or \"{NONE}\" (unset), found \"{s}\"")))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Cfg {
        #[serde(default, with = "crate::optional")]
        clip: Option<f32>,
    }

    #[test]
    fn unset_is_written_and_read_as_none_and_values_round_trip() {
        assert_eq!(toml::to_string(&Cfg { clip: None }).unwrap().trim(), "clip = \"none\"");
        assert_eq!(toml::to_string(&Cfg { clip: Some(0.25) }).unwrap().trim(), "clip = 0.25");
        assert_eq!(toml::from_str::<Cfg>("clip = \"none\"").unwrap(), Cfg { clip: None });
        assert_eq!(toml::from_str::<Cfg>("clip = 0.5").unwrap(), Cfg { clip: Some(0.5) });
        assert_eq!(toml::from_str::<Cfg>("").unwrap(), Cfg { clip: None }, "older configs lack the key");
        let err = toml::from_str::<Cfg>("clip = \"off\"").unwrap_err().to_string();
        assert!(err.contains("\"off\"") && err.contains("\"none\""), "{err}");
    }
}
