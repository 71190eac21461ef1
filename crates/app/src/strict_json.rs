//! JSON read strictly: an object that repeats a key is refused, with the key's path.
//!
//! serde_json's `Value` keeps the last of repeated keys and says nothing, so that
//! `{"itae": 1, "itae": 0}` would weigh the ITAE by 0 while a reader of the file sees 1.
//! [`first_duplicate`] walks the text once more with a visitor that keeps each object's
//! keys, and stops at the first key seen twice.

use std::cell::RefCell;
use std::collections::HashSet;
use std::fmt;

use serde::de::{DeserializeSeed, Error as _, MapAccess, SeqAccess, Visitor};

/// A key repeated in one object: its field path (`objective.weights.itae`, `free[0].name`;
/// a key with dots in quotes, as `--set` writes it) and where the repeat is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Duplicate {
    /// Field path of the repeated key.
    pub path: String,
    /// Line of the repeat (1-based).
    pub line: usize,
    /// Column just after the repeated key (1-based).
    pub column: usize,
}

/// The first key that an object of `text` repeats, if any. `text` is expected to be
/// well-formed JSON (parse it first for the syntax error's message); malformed text gives
/// `None` here.
pub fn first_duplicate(text: &str) -> Option<Duplicate> {
    let found = RefCell::new(None);
    let mut de = serde_json::Deserializer::from_str(text);
    let seed = At {
        path: String::new(),
        found: &found,
    };
    match seed.deserialize(&mut de) {
        Err(e) => found.into_inner().map(|path| Duplicate {
            path,
            line: e.line(),
            column: e.column(),
        }),
        Ok(()) => None,
    }
}

/// A value at `path`; records the path of a repeated key in `found`.
struct At<'a> {
    path: String,
    found: &'a RefCell<Option<String>>,
}

impl At<'_> {
    fn key(&self, key: &str) -> String {
        let key = if key.contains('.') {
            format!("\"{key}\"")
        } else {
            key.to_string()
        };
        if self.path.is_empty() {
            key
        } else {
            format!("{}.{key}", self.path)
        }
    }
}

impl<'de> DeserializeSeed<'de> for At<'_> {
    type Value = ();
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for At<'_> {
    type Value = ();

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen = HashSet::new();
        while let Some(key) = map.next_key::<String>()? {
            let path = self.key(&key);
            if !seen.insert(key) {
                *self.found.borrow_mut() = Some(path);
                return Err(A::Error::custom("duplicate key"));
            }
            map.next_value_seed(At {
                path,
                found: self.found,
            })?;
        }
        Ok(())
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0usize;
        while seq
            .next_element_seed(At {
                path: format!("{}[{i}]", self.path),
                found: self.found,
            })?
            .is_some()
        {
            i += 1;
        }
        Ok(())
    }

    fn visit_bool<E>(self, _: bool) -> Result<(), E> {
        Ok(())
    }
    fn visit_i64<E>(self, _: i64) -> Result<(), E> {
        Ok(())
    }
    fn visit_u64<E>(self, _: u64) -> Result<(), E> {
        Ok(())
    }
    fn visit_f64<E>(self, _: f64) -> Result<(), E> {
        Ok(())
    }
    fn visit_str<E>(self, _: &str) -> Result<(), E> {
        Ok(())
    }
    fn visit_unit<E>(self) -> Result<(), E> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dup(text: &str) -> Option<String> {
        first_duplicate(text).map(|d| d.path)
    }

    #[test]
    fn a_repeated_key_is_found_with_its_path() {
        assert_eq!(dup(r#"{"a": 1, "a": 2}"#).as_deref(), Some("a"));
        let cfg = r#"{"objective": {"weights": {"itae": 1.0, "iae": 0, "itae": 0}}}"#;
        assert_eq!(dup(cfg).as_deref(), Some("objective.weights.itae"));
        let list = r#"{"free": [{"name": "b"}, {"name": "c", "lower": 1, "name": "rho"}]}"#;
        assert_eq!(dup(list).as_deref(), Some("free[1].name"));
        // an escaped spelling of the same key is the same key
        assert_eq!(dup(r#"{"ab": 1, "\u0061b": 2}"#).as_deref(), Some("ab"));
        let dotted = r#"{"p": {"controller.law.k11": 1, "controller.law.k11": 2}}"#;
        assert_eq!(dup(dotted).as_deref(), Some(r#"p."controller.law.k11""#));
        let d = first_duplicate("{\n  \"a\": 1,\n  \"a\": 2\n}").unwrap();
        assert_eq!(d.line, 3);
    }

    #[test]
    fn the_same_key_in_different_objects_is_fine() {
        let ok = r#"{"a": {"x": 1}, "b": {"x": 2}, "c": [{"x": 1}, {"x": 2}], "x": [1, 1]}"#;
        assert_eq!(dup(ok), None);
        assert_eq!(dup("[]"), None);
        assert_eq!(dup("3"), None);
    }
}
