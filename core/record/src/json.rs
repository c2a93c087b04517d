//! JSON Schemas for typed JSON log messages (channels with message encoding `json` and schema
//! encoding `jsonschema`), either derived from a Rust type with `schemars` or given as text.
//!
//! Derived schemas use JSON Schema draft-07 with every sub-schema inlined (no `$ref`), the form
//! Foxglove's message-path completion understands best.

use schemars::generate::SchemaSettings;

use crate::error::{Result, invalid};

/// A named JSON Schema for one kind of JSON message.
#[derive(Clone, Debug, PartialEq)]
pub struct JsonSchema {
    name: String,
    text: String,
}

impl JsonSchema {
    /// A schema from its JSON text; fails unless the text is a JSON object and the name is
    /// non-empty.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Result<Self> {
        let name = name.into();
        let text = text.into();
        if name.trim().is_empty() {
            return Err(invalid("JSON schema name", "got an empty name"));
        }
        match serde_json::from_str::<serde_json::Value>(&text) {
            Ok(serde_json::Value::Object(_)) => Ok(JsonSchema { name, text }),
            Ok(other) => Err(invalid(
                format!("JSON schema `{name}`"),
                format!("expected a JSON object; got `{other}`"),
            )),
            Err(e) => Err(invalid(format!("JSON schema `{name}`"), format!("not valid JSON: {e}"))),
        }
    }

    /// The schema `schemars` derives for `T` (draft-07, sub-schemas inlined), named `name`.
    pub fn derive<T: schemars::JsonSchema>(name: impl Into<String>) -> Result<Self> {
        let generator =
            SchemaSettings::draft07().with(|settings| settings.inline_subschemas = true).into_generator();
        let schema = generator.into_root_schema_for::<T>();
        Self::new(name, schema.as_value().to_string())
    }

    /// The schema's name (the MCAP schema record's name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The schema's JSON text.
    pub fn text(&self) -> &str {
        &self.text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(schemars::JsonSchema)]
    #[allow(dead_code)] // only its schema is used
    struct Inner {
        value: f32,
    }

    #[derive(schemars::JsonSchema)]
    #[allow(dead_code)] // only its schema is used
    struct Outer {
        step: u64,
        inner: Inner,
    }

    #[test]
    fn derived_schema_lists_fields_and_inlines_nested_types() {
        let schema = JsonSchema::derive::<Outer>("test.Outer").expect("derivable");
        let value: serde_json::Value = serde_json::from_str(schema.text()).expect("valid JSON");
        assert_eq!(value["properties"]["step"]["type"], "integer");
        assert_eq!(value["properties"]["inner"]["properties"]["value"]["type"], "number");
        assert!(!schema.text().contains("$ref"), "{}", schema.text());
    }

    #[test]
    fn explicit_schema_must_be_a_json_object() {
        assert!(JsonSchema::new("ok", r#"{"type":"object"}"#).is_ok());
        assert!(JsonSchema::new("list", "[1, 2]").is_err());
        let err = JsonSchema::new("broken", "{").expect_err("not JSON");
        assert!(err.to_string().contains("broken"), "{err}");
        assert!(JsonSchema::new(" ", "{}").is_err());
    }
}
