//! Reading a table of a scene file key by key: each value is taken by its name and
//! converted on its own, so an error names the key's whole path (`shapes[2].smooth`), and
//! the keys left over at the end are errors that list the keys the table accepts.

use crate::error::{Result, TraceError};
use serde::de::DeserializeOwned;

/// One table of a scene file, read key by key ([`Keys::get`], [`Keys::require`]) and then
/// closed with [`Keys::finish`], which refuses any key not taken.
#[derive(Debug, Clone)]
pub struct Keys {
    table: toml::Table,
    path: String,
    accepted: Vec<&'static str>,
    /// Required keys found missing, reported by [`Keys::finish`] after unknown keys (a
    /// misspelt key is both).
    missing: Vec<&'static str>,
    /// A key given in both spellings ([`AMERICAN`]), reported by [`Keys::finish`].
    both: Option<&'static str>,
}

/// Keys the scene format spells the British way (as the whole API does), each with the
/// American spelling it also reads: `center = …` is read as `centre = …`.
pub const AMERICAN: [(&str, &str); 3] = [
    ("centre", "center"),
    ("colour", "color"),
    ("tracks_centre", "tracks_center"),
];

/// The TOML type of a value, for messages ("a string", "an integer", …).
pub fn kind_of(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a float",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// A schema error at `field` (a key's path).
pub fn schema_error(field: impl Into<String>, message: impl Into<String>) -> TraceError {
    TraceError::Schema {
        field: field.into(),
        message: message.into(),
    }
}

impl Keys {
    /// The table `value` found at `path` (`shapes[2]`, `materials.disc.pattern`); any other
    /// value is an error naming the path and what it is.
    pub fn new(value: toml::Value, path: impl Into<String>) -> Result<Keys> {
        let path = path.into();
        match value {
            toml::Value::Table(table) => Ok(Keys::of(table, path)),
            other => Err(schema_error(
                path,
                format!("expected a table, found {}", kind_of(&other)),
            )),
        }
    }

    /// The table `table` found at `path`, its American spellings ([`AMERICAN`]) read as
    /// the British ones.
    pub fn of(mut table: toml::Table, path: impl Into<String>) -> Keys {
        let mut both = None;
        for (british, american) in AMERICAN {
            if let Some(v) = table.remove(american) {
                if table.contains_key(british) {
                    both = Some(british);
                } else {
                    table.insert(british.to_string(), v);
                }
            }
        }
        Keys {
            table,
            path: path.into(),
            accepted: Vec::new(),
            missing: Vec::new(),
            both,
        }
    }

    /// The table's own path.
    pub fn path(&self) -> &str {
        &self.path
    }

    /// The path of `key` in this table.
    pub fn path_of(&self, key: &str) -> String {
        if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        }
    }

    /// Whether `key` is present (and not yet taken).
    pub fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    /// The keys not yet taken.
    pub fn remaining(&self) -> impl Iterator<Item = &str> {
        self.table.keys().map(String::as_str)
    }

    /// Marks `key` as one the table accepts (for the list of [`Keys::finish`]) without
    /// taking it.
    pub fn accept(&mut self, key: &'static str) {
        if !self.accepted.contains(&key) {
            self.accepted.push(key);
        }
    }

    /// Takes the raw value of `key`, if present.
    pub fn value(&mut self, key: &'static str) -> Option<toml::Value> {
        self.accept(key);
        self.table.remove(key)
    }

    /// Puts `value` at `key` (a table assembled from another's keys).
    pub fn insert(&mut self, key: &'static str, value: toml::Value) {
        self.accept(key);
        self.table.insert(key.to_string(), value);
    }

    /// Takes and converts `key`, if present; a value of the wrong type is an error naming
    /// the key, the value and the type expected.
    pub fn get<T: DeserializeOwned>(&mut self, key: &'static str) -> Result<Option<T>> {
        let field = self.path_of(key);
        match self.value(key) {
            None => Ok(None),
            Some(v) => v
                .try_into::<T>()
                .map(Some)
                .map_err(|e| schema_error(field, e.message().to_string())),
        }
    }

    /// Takes and converts `key`, which must be present: when it is not, the default
    /// stands in and [`Keys::finish`] reports it (after any unknown key, which may be
    /// the same key misspelt).
    pub fn require<T: DeserializeOwned + Default>(&mut self, key: &'static str) -> Result<T> {
        match self.get(key)? {
            Some(v) => Ok(v),
            None => {
                self.missing.push(key);
                Ok(T::default())
            }
        }
    }

    /// The string at `key` (`type`), which must be present, naming one of `known`.
    pub fn kind(&mut self, key: &'static str, known: &[&str]) -> Result<String> {
        match self.get::<String>(key)? {
            Some(v) => Ok(v),
            None => Err(schema_error(
                self.path_of(key),
                format!(
                    "missing (this key is required: one of {})",
                    known.join(", ")
                ),
            )),
        }
    }

    /// Takes the table at `key`, if present.
    pub fn table(&mut self, key: &'static str) -> Result<Option<Keys>> {
        let field = self.path_of(key);
        self.value(key).map(|v| Keys::new(v, field)).transpose()
    }

    /// The rest of the table, untouched (for readers of their own, such as shape
    /// extensions).
    pub fn into_table(self) -> toml::Table {
        self.table
    }

    /// Refuses the keys not taken: the first is an error naming it and the keys this table
    /// accepts.
    pub fn finish(self) -> Result<()> {
        if let Some(k) = self.both {
            let american = AMERICAN
                .iter()
                .find(|(b, _)| *b == k)
                .map_or("", |(_, a)| a);
            return Err(schema_error(
                self.path_of(k),
                format!("given twice, as `{k}` and as `{american}` (one key, two spellings)"),
            ));
        }
        if let Some(k) = self.table.keys().next() {
            return Err(TraceError::Unknown {
                field: self.path.clone(),
                kind: "key",
                name: k.clone(),
                known: self.accepted.join(", "),
            });
        }
        match self.missing.first() {
            Some(k) => Err(schema_error(
                self.path_of(k),
                "missing (this key is required)",
            )),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(text: &str) -> Keys {
        Keys::of(toml::from_str(text).unwrap(), "shapes[2]")
    }

    #[test]
    fn a_type_error_names_the_key_and_the_type() {
        let mut k = keys("smooth = 1");
        let e = k.get::<bool>("smooth").unwrap_err().to_string();
        assert!(
            e.starts_with("shapes[2].smooth: ") && e.contains("boolean"),
            "{e}"
        );
    }

    #[test]
    fn a_left_over_key_is_named_with_the_accepted_ones() {
        let mut k = keys("radius = 1.0\nradus = 2.0");
        k.get::<f32>("radius").unwrap();
        k.accept("centre");
        let e = k.finish().unwrap_err().to_string();
        assert!(
            e.contains("shapes[2]") && e.contains("radus") && e.contains("radius, centre"),
            "{e}"
        );
    }

    #[test]
    fn a_missing_key_is_named() {
        let mut k = keys("");
        k.require::<f32>("radius").unwrap();
        let e = k.finish().unwrap_err().to_string();
        assert!(
            e.contains("shapes[2].radius") && e.contains("required"),
            "{e}"
        );
    }

    #[test]
    fn american_spellings_read_as_the_british_keys() {
        let mut k = keys("center = [1.0, 2.0, 3.0]\ncolor = [0.5, 0.5, 0.5]");
        let c: Option<[f32; 3]> = k.get("centre").unwrap();
        assert_eq!(c, Some([1.0, 2.0, 3.0]));
        assert!(k.get::<[f32; 3]>("colour").unwrap().is_some());
        k.finish().unwrap();
        let mut k = keys("center = [1.0, 2.0, 3.0]\ncentre = [0.0, 0.0, 0.0]");
        let _ = k.get::<[f32; 3]>("centre");
        let e = k.finish().unwrap_err().to_string();
        assert!(e.contains("`centre`") && e.contains("`center`"), "{e}");
    }
}
