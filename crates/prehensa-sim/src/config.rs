//! Reading human-edited TOML files: every field checked, every problem reported at once with
//! the file and the dotted field path (model files, scenes, scenarios all read through this).

use std::fmt;

use toml::{Table, Value};

/// One thing wrong in a configuration file.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    /// Dotted path of the field, e.g. `index.proximal.length_mm`.
    pub field: String,
    /// What was expected and what was found.
    pub message: String,
}

/// A file that could not be used, with every problem found in it.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub struct ConfigError {
    /// The file (or `<string>` for text given directly).
    pub file: String,
    /// What kind of file it is, for the message ("hand model", "scene").
    pub what: &'static str,
    /// All problems, in file order.
    pub problems: Vec<Problem>,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(f, "{}: {} problem{} in the {}", self.file, n, if n == 1 { "" } else { "s" }, self.what)?;
        for p in &self.problems {
            write!(f, "\n  {}: {}", p.field, p.message)?;
        }
        Ok(())
    }
}

/// Walks a TOML table, recording problems instead of stopping at the first.
pub struct Reader {
    /// Problems found so far.
    pub problems: Vec<Problem>,
}

impl Default for Reader {
    fn default() -> Self {
        Self::new()
    }
}

impl Reader {
    /// An empty reader.
    pub fn new() -> Self {
        Self { problems: Vec::new() }
    }

    /// Parses TOML text into a table, or the syntax error as the one problem.
    pub fn parse(text: &str) -> Result<Table, Problem> {
        text.parse().map_err(|e: toml::de::Error| Problem { field: "(syntax)".into(), message: e.to_string().trim().replace('\n', " ") })
    }

    /// The problems as an error for `file`, if there are any.
    pub fn finish(self, file: &str, what: &'static str) -> Result<(), ConfigError> {
        if self.problems.is_empty() {
            Ok(())
        } else {
            Err(ConfigError { file: file.into(), what, problems: self.problems })
        }
    }

    pub fn problem(&mut self, field: &str, message: impl Into<String>) {
        self.problems.push(Problem { field: field.to_string(), message: message.into() });
    }

    pub fn path(prefix: &str, key: &str) -> String {
        if prefix.is_empty() {
            key.to_string()
        } else {
            format!("{prefix}.{key}")
        }
    }

    /// Reports keys of `table` not in `allowed`.
    pub fn unknown_keys(&mut self, table: &Table, prefix: &str, allowed: &[&str]) {
        for key in table.keys() {
            if !allowed.contains(&key.as_str()) {
                self.problem(&Self::path(prefix, key), format!("unknown key (expected one of: {})", allowed.join(", ")));
            }
        }
    }

    pub fn get<'t>(&mut self, table: &'t Table, prefix: &str, key: &str) -> Option<&'t Value> {
        let v = table.get(key);
        if v.is_none() {
            self.problem(&Self::path(prefix, key), "missing");
        }
        v
    }

    pub fn table<'t>(&mut self, table: &'t Table, prefix: &str, key: &str) -> Option<&'t Table> {
        match self.get(table, prefix, key)? {
            Value::Table(t) => Some(t),
            other => {
                self.problem(&Self::path(prefix, key), format!("expected a table, got {}", other.type_str()));
                None
            }
        }
    }

    /// A sub-table if the key is there (nothing is reported when it is absent).
    pub fn table_if_present<'t>(&mut self, table: &'t Table, prefix: &str, key: &str) -> Option<&'t Table> {
        if table.contains_key(key) {
            self.table(table, prefix, key)
        } else {
            None
        }
    }

    pub fn string(&mut self, table: &Table, prefix: &str, key: &str) -> Option<String> {
        match self.get(table, prefix, key)? {
            Value::String(s) => Some(s.clone()),
            other => {
                self.problem(&Self::path(prefix, key), format!("expected a string, got {}", other.type_str()));
                None
            }
        }
    }

    /// A string field read through `parse`; `default` applies when the key is absent (`None`
    /// makes it required). `expected` lists the accepted values for the message.
    pub fn choice<T>(&mut self, table: &Table, prefix: &str, key: &str, default: Option<&str>, parse: impl Fn(&str) -> Option<T>, expected: &str) -> Option<T> {
        let text = match (table.contains_key(key), default) {
            (false, Some(d)) => d.to_string(),
            _ => self.string(table, prefix, key)?,
        };
        let value = parse(&text);
        if value.is_none() {
            self.problem(&Self::path(prefix, key), format!("expected {expected}, got \"{text}\""));
        }
        value
    }

    /// A positive number, or `default` when the key is absent.
    pub fn positive_or(&mut self, table: &Table, prefix: &str, key: &str, what: &str, default: f64) -> Option<f64> {
        if table.contains_key(key) {
            self.positive(table, prefix, key, what)
        } else {
            Some(default)
        }
    }

    pub fn as_number(v: &Value) -> Option<f64> {
        match v {
            Value::Float(x) => Some(*x),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }

    pub fn number(&mut self, table: &Table, prefix: &str, key: &str) -> Option<f64> {
        let v = self.get(table, prefix, key)?;
        match Self::as_number(v) {
            Some(x) if x.is_finite() => Some(x),
            Some(x) => {
                self.problem(&Self::path(prefix, key), format!("expected a finite number, got {x}"));
                None
            }
            None => {
                self.problem(&Self::path(prefix, key), format!("expected a number, got {}", v.type_str()));
                None
            }
        }
    }

    /// A strictly positive number; `what` says what it is in the message.
    pub fn positive(&mut self, table: &Table, prefix: &str, key: &str, what: &str) -> Option<f64> {
        let x = self.number(table, prefix, key)?;
        if x > 0.0 {
            Some(x)
        } else {
            self.problem(&Self::path(prefix, key), format!("expected a positive {what}, got {x}"));
            None
        }
    }

    pub fn numbers<const N: usize>(&mut self, table: &Table, prefix: &str, key: &str) -> Option<[f64; N]> {
        let field = Self::path(prefix, key);
        let v = self.get(table, prefix, key)?;
        let Value::Array(items) = v else {
            self.problem(&field, format!("expected an array of {N} numbers, got {}", v.type_str()));
            return None;
        };
        let values: Option<Vec<f64>> = items.iter().map(Self::as_number).collect();
        match values {
            Some(vals) if vals.len() == N && vals.iter().all(|x| x.is_finite()) => vals.try_into().ok(),
            _ => {
                self.problem(&field, format!("expected an array of {N} finite numbers, got {v}"));
                None
            }
        }
    }

    /// A number within `[min, max]`; `what` says what it is in the message.
    pub fn number_in(&mut self, table: &Table, prefix: &str, key: &str, min: f64, max: f64, what: &str) -> Option<f64> {
        let x = self.number(table, prefix, key)?;
        if (min..=max).contains(&x) {
            Some(x)
        } else {
            self.problem(&Self::path(prefix, key), format!("expected {what} in [{min}, {max}], got {x}"));
            None
        }
    }

    /// A boolean, or `default` when the key is absent.
    pub fn boolean_or(&mut self, table: &Table, prefix: &str, key: &str, default: bool) -> Option<bool> {
        match table.get(key) {
            None => Some(default),
            Some(Value::Boolean(b)) => Some(*b),
            Some(other) => {
                self.problem(&Self::path(prefix, key), format!("expected true or false, got {}", other.type_str()));
                None
            }
        }
    }

    /// A non-empty array of rows of `N` finite numbers each (a table of measurements).
    pub fn rows<const N: usize>(&mut self, table: &Table, prefix: &str, key: &str) -> Option<Vec<[f64; N]>> {
        let field = Self::path(prefix, key);
        let v = self.get(table, prefix, key)?;
        let rows: Option<Vec<[f64; N]>> = match v {
            Value::Array(items) if !items.is_empty() => items
                .iter()
                .map(|row| match row {
                    Value::Array(cells) if cells.len() == N => {
                        let values: Option<Vec<f64>> = cells.iter().map(Self::as_number).filter(|x| x.is_some_and(f64::is_finite)).collect();
                        values.filter(|v| v.len() == N).and_then(|v| v.try_into().ok())
                    }
                    _ => None,
                })
                .collect(),
            _ => None,
        };
        if rows.is_none() {
            self.problem(&field, format!("expected a non-empty array of rows of {N} finite numbers, got {v}"));
        }
        rows
    }

    /// The tables of an array of tables (`[[key]]`) with their dotted paths (`key[i]`); none
    /// when the key is absent.
    pub fn array_of_tables<'t>(&mut self, root: &'t Table, key: &str) -> Vec<(String, &'t Table)> {
        match root.get(key) {
            None => Vec::new(),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .filter_map(|(i, v)| match v {
                    Value::Table(t) => Some((format!("{key}[{i}]"), t)),
                    other => {
                        self.problem(&format!("{key}[{i}]"), format!("expected a table, got {}", other.type_str()));
                        None
                    }
                })
                .collect(),
            Some(other) => {
                self.problem(key, format!("expected an array of tables ([[{key}]]), got {}", other.type_str()));
                Vec::new()
            }
        }
    }

    /// A non-empty array of finite numbers.
    pub fn number_list(&mut self, table: &Table, prefix: &str, key: &str) -> Option<Vec<f64>> {
        let v = self.get(table, prefix, key)?;
        let values: Option<Vec<f64>> = match v {
            Value::Array(items) if !items.is_empty() => items.iter().map(|x| Self::as_number(x).filter(|x| x.is_finite())).collect(),
            _ => None,
        };
        if values.is_none() {
            self.problem(&Self::path(prefix, key), format!("expected a non-empty array of finite numbers, got {v}"));
        }
        values
    }
}
