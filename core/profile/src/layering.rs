//! The one rule by which configuration layers are laid over each other (profile defaults, a
//! config file, `--set` overrides, a checkpoint's stored config over today's defaults).
//!
//! Merging is strict: a key that the base does not have is a typo and an error that lists the
//! keys that do exist, and a value of the wrong type is an error that names the expected type
//! (an integer is accepted where the base has a float, and an optional key's unset value
//! [`crate::optional::NONE`] and a value replace each other). Tables merge key by key, with two
//! exceptions: an empty table in the base is open (free-form sections accept any keys), and a
//! table that names a different variant than the base's (`kind = …`, e.g.
//! `learn.reward.style`) replaces it whole, so that fields of the other variant do not leak in;
//! its own fields are checked when the owner deserializes it.

use toml::{Table, Value};

/// Why a layer could not be laid over its base.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LayerError {
    /// A key that the defaults do not have.
    #[error("{source_name}: unknown config key `{key}`; known keys{at}: {known}")]
    UnknownKey {
        /// Where the key came from (a file path or `--set`).
        source_name: String,
        /// The full dotted key.
        key: String,
        /// " in `section`" or empty at the top level.
        at: String,
        /// Comma-separated known keys at that level.
        known: String,
    },
    /// A value of the wrong type.
    #[error("{source_name}: config key `{key}` = {value} has type {found}, expected {expected}")]
    WrongType {
        /// Where the value came from.
        source_name: String,
        /// The full dotted key.
        key: String,
        /// The offending value, as TOML.
        value: String,
        /// Its type.
        found: &'static str,
        /// The type of the default.
        expected: &'static str,
    },
}

/// The key of a table that names which variant of a tagged enum it holds.
pub const VARIANT_KEY: &str = "kind";

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "string",
        Value::Integer(_) => "integer",
        Value::Float(_) => "float",
        Value::Boolean(_) => "boolean",
        Value::Datetime(_) => "datetime",
        Value::Array(_) => "array",
        Value::Table(_) => "table",
    }
}

fn join_key(prefix: &str, key: &str) -> String {
    if prefix.is_empty() { key.to_string() } else { format!("{prefix}.{key}") }
}

/// Checks that `new` may replace `old` and returns the value to store (integers are accepted
/// where the default is a float and stored as floats).
fn coerce(old: &Value, new: &Value, key: &str, source_name: &str) -> Result<Value, LayerError> {
    match (old, new) {
        (Value::Float(_), Value::Integer(i)) => Ok(Value::Float(*i as f64)),
        // An optional key: unset and set replace each other (the owner checks the value's type).
        (Value::String(s), _) | (_, Value::String(s)) if s == crate::optional::NONE => Ok(new.clone()),
        (a, b) if std::mem::discriminant(a) == std::mem::discriminant(b) => Ok(new.clone()),
        _ => Err(LayerError::WrongType {
            source_name: source_name.to_string(),
            key: key.to_string(),
            value: new.to_string(),
            found: type_name(new),
            expected: type_name(old),
        }),
    }
}

/// Whether `overlay` names a variant (`kind`) other than the one `base` holds.
fn names_another_variant(base: &Table, overlay: &Table) -> bool {
    matches!((base.get(VARIANT_KEY), overlay.get(VARIANT_KEY)), (Some(a), Some(b)) if a != b)
}

/// Merges `overlay` into `base` by the module's rule; `prefix` is the dotted path of `base`
/// (empty at the top) and `source_name` names the layer in errors.
pub fn merge_strict(
    base: &mut Table,
    overlay: &Table,
    prefix: &str,
    source_name: &str,
) -> Result<(), LayerError> {
    let open = base.is_empty();
    for (key, new) in overlay {
        let full = join_key(prefix, key);
        match (base.get_mut(key), new) {
            (Some(Value::Table(sub)), Value::Table(new_sub)) if names_another_variant(sub, new_sub) => {
                *sub = new_sub.clone()
            }
            (Some(Value::Table(sub)), Value::Table(new_sub)) => {
                merge_strict(sub, new_sub, &full, source_name)?
            }
            // Anything else replaces a value of its own type (a table by a scalar is a type error).
            (Some(old), _) => *old = coerce(old, new, &full, source_name)?,
            (None, _) if open => {
                base.insert(key.clone(), new.clone());
            }
            (None, _) => {
                let mut known: Vec<&str> = base.keys().map(String::as_str).collect();
                known.sort_unstable();
                return Err(LayerError::UnknownKey {
                    source_name: source_name.to_string(),
                    key: full,
                    at: if prefix.is_empty() { String::new() } else { format!(" in `{prefix}`") },
                    known: known.join(", "),
                });
            }
        }
    }
    Ok(())
}

/// Completes a config written by this framework (a checkpoint's stored config) with the keys of
/// `defaults` it lacks, for configs saved before a key existed: the same rule seen from the
/// other side. Keys the stored config has are kept whatever `defaults` says (an optional key
/// that the defaults leave out is no error here; the owner's deserializer checks every key), and
/// a table naming another variant than the default's takes nothing from it.
pub fn fill_missing(stored: &mut Table, defaults: &Table) {
    for (key, default) in defaults {
        match (stored.get_mut(key), default) {
            (None, _) => {
                stored.insert(key.clone(), default.clone());
            }
            (Some(Value::Table(sub)), Value::Table(default_sub))
                if !names_another_variant(default_sub, sub) =>
            {
                fill_missing(sub, default_sub)
            }
            _ => {}
        }
    }
}

/// Rewrites every float of `table` that is exactly an `f32` (the framework's configs are f32)
/// as the shortest decimal that reads back as the same `f32`, so a printed config says
/// `0.85`, not `0.8500000238418579`. Other floats are left as they are.
pub fn shorten_f32_floats(table: &mut Table) {
    fn shorten(v: &mut Value) {
        match v {
            Value::Float(x) if (*x as f32) as f64 == *x && x.is_finite() => {
                if let Ok(short) = (*x as f32).to_string().parse::<f64>() {
                    *x = short;
                }
            }
            Value::Table(t) => t.iter_mut().for_each(|(_, v)| shorten(v)),
            Value::Array(a) => a.iter_mut().for_each(shorten),
            _ => {}
        }
    }
    table.iter_mut().for_each(|(_, v)| shorten(v));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Table {
        r#"
            seed = 1
            rate = 0.5
            [style]
            kind = "constant"
            value = 0.3
            [free]
        "#
        .parse()
        .unwrap()
    }

    #[test]
    fn known_keys_merge_integers_become_floats_and_free_tables_take_anything() {
        let mut t = base();
        let over: Table = "rate = 1\n[style]\nvalue = 0.4\n[free]\nanything = true\n".parse().unwrap();
        merge_strict(&mut t, &over, "", "layer").unwrap();
        assert_eq!(t["rate"].as_float(), Some(1.0));
        assert_eq!(t["style"]["value"].as_float(), Some(0.4));
        assert_eq!(t["free"]["anything"].as_bool(), Some(true));
    }

    #[test]
    fn another_variant_replaces_the_table_whole() {
        let mut t = base();
        let over: Table = "[style]\nkind = \"ramp\"\nstart = 0.1\nend = 0.3\n".parse().unwrap();
        merge_strict(&mut t, &over, "", "layer").unwrap();
        assert_eq!(t["style"].as_table().unwrap(), over["style"].as_table().unwrap());
        // The same variant merges key by key, and its unknown keys are still errors.
        let mut t = base();
        let over: Table = "[style]\nkind = \"constant\"\nstart = 0.1\n".parse().unwrap();
        let err = merge_strict(&mut t, &over, "", "my.toml").unwrap_err().to_string();
        assert!(
            err.contains("my.toml") && err.contains("style.start") && err.contains("kind, value"),
            "{err}"
        );
    }

    #[test]
    fn a_stored_config_keeps_its_keys_and_gains_the_missing_defaults() {
        let mut stored: Table =
            "seed = 9\nextra = 1\n[style]\nkind = \"ramp\"\nstart = 0.1\n".parse().unwrap();
        fill_missing(&mut stored, &base());
        assert_eq!(stored["seed"].as_integer(), Some(9));
        assert_eq!(stored["extra"].as_integer(), Some(1), "an optional key the defaults omit stays");
        assert_eq!(stored["rate"].as_float(), Some(0.5), "a key saved before it existed is filled in");
        assert!(stored["style"].get("value").is_none(), "another variant takes nothing from the default");
        let mut old: Table = "[style]\nkind = \"constant\"\n".parse().unwrap();
        fill_missing(&mut old, &base());
        assert_eq!(old["style"]["value"].as_float(), Some(0.3));
    }

    #[test]
    fn printed_f32_values_are_short_and_read_back_the_same() {
        let mut t = Table::new();
        t.insert("a".into(), Value::Float(0.85f32 as f64));
        t.insert("b".into(), Value::Array(vec![Value::Float(0.7f32 as f64), Value::Integer(3)]));
        t.insert("c".into(), Value::Float(0.1));
        shorten_f32_floats(&mut t);
        assert_eq!(t["a"].as_float(), Some(0.85));
        assert_eq!(t["b"][0].as_float(), Some(0.7));
        assert_eq!(t["c"].as_float(), Some(0.1), "not an f32 value: unchanged");
        assert_eq!(t["a"].as_float().map(|x| x as f32), Some(0.85f32));
    }

    #[test]
    fn wrong_types_and_unknown_keys_are_named() {
        let mut t = base();
        let over: Table = "seed = \"one\"".parse().unwrap();
        let err = merge_strict(&mut t, &over, "", "--set").unwrap_err().to_string();
        assert!(
            err.contains("`seed`") && err.contains("expected integer") && err.contains("string"),
            "{err}"
        );
        let over: Table = "style = 3".parse().unwrap();
        let err = merge_strict(&mut t, &over, "", "--set").unwrap_err().to_string();
        assert!(err.contains("`style`") && err.contains("expected table"), "{err}");
        let over: Table = "sed = 2".parse().unwrap();
        let err = merge_strict(&mut t, &over, "", "--set").unwrap_err().to_string();
        assert!(err.contains("`sed`") && err.contains("rate, seed"), "{err}");
    }

    /// An optional key's unset value and a value replace each other; other strings do not.
    #[test]
    fn an_optional_key_can_be_set_and_unset() {
        let mut t: Table = "clip = \"none\"\nname = \"a\"".parse().unwrap();
        merge_strict(&mut t, &"clip = 0.2".parse().unwrap(), "", "--set").unwrap();
        assert_eq!(t["clip"], Value::Float(0.2));
        merge_strict(&mut t, &"clip = \"none\"".parse().unwrap(), "", "--set").unwrap();
        assert_eq!(t["clip"], Value::String("none".into()));
        let err = merge_strict(&mut t, &"name = 3".parse().unwrap(), "", "--set").unwrap_err().to_string();
        assert!(err.contains("`name`") && err.contains("expected string"), "{err}");
    }
}
