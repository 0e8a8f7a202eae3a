//! A table of a sweep file that is not a parameter section (`[optimize]`, `[sensitivity]`),
//! read key by key: each refusal names the file and `table.key` and says what was expected.

use super::SpecError;

/// The table `name` of the sweep file `file`.
pub(crate) struct Section<'a> {
    pub(crate) t: &'a toml::Table,
    pub(crate) file: &'a str,
    pub(crate) name: &'static str,
}

impl<'a> Section<'a> {
    /// The refusal of `name.key`.
    pub(crate) fn err(&self, key: &str, msg: impl Into<String>) -> SpecError {
        SpecError {
            file: self.file.into(),
            key: format!("{}.{key}", self.name),
            row: None,
            msg: msg.into(),
        }
    }

    /// A string key, if given.
    pub(crate) fn text(&self, key: &str) -> Result<Option<&'a str>, SpecError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.err(key, format!("expected a string, got {v}"))),
        }
    }

    /// A whole number `>= min`, if given.
    pub(crate) fn whole(&self, key: &str, min: i64) -> Result<Option<u64>, SpecError> {
        match self.t.get(key) {
            None => Ok(None),
            Some(toml::Value::Integer(i)) if *i >= min => Ok(Some(*i as u64)),
            Some(v) => Err(self.err(key, format!("expected a whole number >= {min}, got {v}"))),
        }
    }
}
