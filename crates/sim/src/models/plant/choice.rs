//! What the plant registry (`plants!` in [`super`]) derives: the config's tagged choice
//! [`super::PlantParams`] and the validated [`super::AnyPlant`], with their dispatch; and
//! the one thing serde's derives cannot say: a `kind` that may be left out.
//!
//! A `plant` without `kind` is the default kind ([`super::DEFAULT_KIND`], the PMDC: every
//! config before plants were a choice), and the default kind is written without `kind`,
//! so that such a config's canonical form — and so the config hash a tuned record and a
//! checkpoint carry — stays what it was. Reading adds the missing `kind` at the end of the
//! object and hands it to the derived internally tagged form, so that every other error
//! (an unknown kind or field, a wrong type) is serde's, as for any tagged block.

use serde::de::value::{MapAccessDeserializer, StrDeserializer, StringDeserializer};
use serde::de::{DeserializeSeed, IntoDeserializer, MapAccess, Visitor};
use serde::Deserialize;

/// The registry's consumer: `plants! { /// doc \n Variant => "kind", Model, Params; … }`
/// defines [`super::PlantParams`] (and its serde form `Tagged`), [`super::AnyPlant`] and
/// their dispatch (one `match` each, here).
macro_rules! plants {
    ($( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident, $params:ident; )+) => {
        /// A plant and its parameters as written in a config, tagged by `kind`; a `plant`
        /// without `kind` is the PMDC (see [`DEFAULT_KIND`]).
        #[derive(Debug, Clone, PartialEq)]
        pub enum PlantParams {
            $( $(#[$attr])* $variant($params), )+
        }

        /// A validated plant of any registered kind, as a controller scenario holds it:
        /// a [`crate::closed_loop::ClosedLoop`] on it matches it once per run
        /// ([`WithPlant`]) and runs the concrete plant's loop.
        #[derive(Debug, Clone, PartialEq)]
        pub enum AnyPlant {
            $( $(#[$attr])* $variant($model), )+
        }

        /// A plant of the registry, tagged by `kind`; a `plant` without `kind` is a PMDC.
        #[derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
        #[serde(tag = "kind", deny_unknown_fields)]
        enum Tagged {
            $( $(#[$attr])* #[serde(rename = $kind)] $variant($params), )+
        }

        impl From<Tagged> for PlantParams {
            fn from(t: Tagged) -> Self {
                match t {
                    $( Tagged::$variant(p) => PlantParams::$variant(p), )+
                }
            }
        }

        impl PlantParams {
            /// Every kind, in the registry's order.
            pub const KINDS: &'static [&'static str] = &[$($kind),+];

            /// Its config `kind`.
            pub fn kind(&self) -> &'static str {
                match self {
                    $( PlantParams::$variant(_) => $kind, )+
                }
            }

            /// Every rule the parameters break (names as in the config, under `plant`).
            pub fn problems(&self) -> Vec<$crate::ParamError> {
                match self {
                    $( PlantParams::$variant(p) => $model::problems(p), )+
                }
            }

            /// The validated plant, or the first rule broken.
            pub fn build(&self) -> Result<AnyPlant, $crate::ParamError> {
                match self {
                    $( PlantParams::$variant(p) => $model::new(<$params as Clone>::clone(p)).map(AnyPlant::$variant), )+
                }
            }

            /// Whether the plant's dynamics see the load's rate ([`Plant::LOAD_RATE`]).
            pub fn load_rate(&self) -> bool {
                match self {
                    $( PlantParams::$variant(_) => <$model as Plant>::LOAD_RATE, )+
                }
            }
        }

        impl serde::Serialize for PlantParams {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                match self {
                    $(
                        PlantParams::$variant(p) if $kind == DEFAULT_KIND => serde::Serialize::serialize(p, s),
                        PlantParams::$variant(p) => {
                            serde::Serialize::serialize(&Tagged::$variant(<$params as Clone>::clone(p)), s)
                        }
                    )+
                }
            }
        }

        impl<'de> serde::Deserialize<'de> for PlantParams {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                choice::with_default_kind::<Tagged, D>(d, DEFAULT_KIND).map(PlantParams::from)
            }
        }

        impl schemars::JsonSchema for PlantParams {
            fn schema_name() -> std::borrow::Cow<'static, str> {
                "PlantParams".into()
            }

            fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
                choice::kind_optional(<Tagged as schemars::JsonSchema>::json_schema(g), DEFAULT_KIND)
            }
        }

        impl AnyPlant {
            /// Its config `kind`.
            pub fn kind(&self) -> &'static str {
                match self {
                    $( AnyPlant::$variant(_) => $kind, )+
                }
            }

            /// Display name ([`Plant::NAME`]).
            pub fn name(&self) -> &'static str {
                match self {
                    $( AnyPlant::$variant(_) => <$model as Plant>::NAME, )+
                }
            }

            /// Whether its dynamics see the load's rate ([`Plant::LOAD_RATE`]).
            pub fn load_rate(&self) -> bool {
                match self {
                    $( AnyPlant::$variant(_) => <$model as Plant>::LOAD_RATE, )+
                }
            }

            /// Its signals' names and units ([`Plant::SIGNALS`]).
            pub fn signals(&self) -> Signals {
                match self {
                    $( AnyPlant::$variant(_) => <$model as Plant>::SIGNALS, )+
                }
            }

            /// The input gain b ([`Plant::input_gain`]).
            pub fn input_gain(&self) -> f64 {
                match self {
                    $( AnyPlant::$variant(p) => p.input_gain(), )+
                }
            }

            /// The Coulomb friction it includes, if any ([`Plant::coulomb_friction`]).
            pub fn coulomb_friction(&self) -> Option<f64> {
                match self {
                    $( AnyPlant::$variant(p) => p.coulomb_friction(), )+
                }
            }
        }

        impl WithPlant for AnyPlant {
            #[inline]
            fn with<F: OnPlant>(&self, f: F) -> F::Out {
                match self {
                    $( AnyPlant::$variant(p) => f.on(p), )+
                }
            }
        }
    };
}
pub(crate) use plants;

/// Read a map as `T`, an internally tagged enum (`tag = "kind"`), with `kind` set to
/// `default` where the map has none.
pub(crate) fn with_default_kind<'de, T, D>(d: D, default: &'static str) -> Result<T, D::Error>
where
    T: Deserialize<'de>,
    D: serde::Deserializer<'de>,
{
    struct V<T>(&'static str, std::marker::PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "an object tagged by `kind` (default `{}`)", self.0)
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
            T::deserialize(MapAccessDeserializer::new(WithKind {
                map,
                default: self.0,
                seen: false,
                added: Added::No,
            }))
        }
    }
    d.deserialize_map(V(default, std::marker::PhantomData))
}

/// Where the added `kind` entry stands.
#[derive(PartialEq)]
enum Added {
    No,
    Key,
    Value,
}

/// A map with a `kind` entry added at its end if it has none.
struct WithKind<A> {
    map: A,
    default: &'static str,
    seen: bool,
    added: Added,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for WithKind<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        if self.added != Added::No {
            return Ok(None);
        }
        match self.map.next_key::<String>()? {
            Some(key) => {
                self.seen |= key == "kind";
                let key: StringDeserializer<A::Error> = key.into_deserializer();
                seed.deserialize(key).map(Some)
            }
            None if self.seen => Ok(None),
            None => {
                self.added = Added::Key;
                let key: StrDeserializer<A::Error> = "kind".into_deserializer();
                seed.deserialize(key).map(Some)
            }
        }
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        if self.added == Added::Key {
            self.added = Added::Value;
            let value: StrDeserializer<A::Error> = self.default.into_deserializer();
            return seed.deserialize(value);
        }
        self.map.next_value_seed(seed)
    }
}

/// The schema of a tagged enum (`oneOf` one object per kind) with `kind` optional in the
/// branch of `default`, which says so by its `default`.
pub(crate) fn kind_optional(mut schema: schemars::Schema, default: &str) -> schemars::Schema {
    let Some(branches) = schema.get_mut("oneOf").and_then(|b| b.as_array_mut()) else {
        return schema;
    };
    for b in branches {
        if b.pointer("/properties/kind/const").and_then(|k| k.as_str()) != Some(default) {
            continue;
        }
        if let Some(required) = b.get_mut("required").and_then(|r| r.as_array_mut()) {
            required.retain(|r| r.as_str() != Some("kind"));
        }
        if let Some(kind) = b
            .pointer_mut("/properties/kind")
            .and_then(|k| k.as_object_mut())
        {
            kind.insert("default".into(), default.into());
        }
    }
    schema
}

#[cfg(test)]
mod tests {
    use crate::plant::{PlantParams, PmdcParams, DEFAULT_KIND};

    fn parse(text: &str) -> Result<PlantParams, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }

    /// A `plant` without `kind` is the PMDC, as is one with `"kind": "pmdc"` (anywhere in
    /// the object); the PMDC is written without `kind`, and reads back the same.
    #[test]
    fn the_kind_defaults_to_the_pmdc_and_is_not_written_for_it() {
        let want = PlantParams::Pmdc(PmdcParams {
            fc: 0.25,
            ..PmdcParams::PAPER
        });
        assert_eq!(parse(r#"{ "fc": 0.25 }"#).unwrap(), want);
        assert_eq!(parse(r#"{ "kind": "pmdc", "fc": 0.25 }"#).unwrap(), want);
        assert_eq!(parse(r#"{ "fc": 0.25, "kind": "pmdc" }"#).unwrap(), want);
        assert_eq!(
            parse("{}").unwrap(),
            PlantParams::default(),
            "every field has its default"
        );
        let written = serde_json::to_value(&want).unwrap();
        assert!(written.get("kind").is_none(), "{written}");
        assert_eq!(
            written,
            serde_json::to_value(PmdcParams {
                fc: 0.25,
                ..PmdcParams::PAPER
            })
            .unwrap(),
            "written as the PMDC's parameters were before plants were a choice"
        );
        assert_eq!(parse(&written.to_string()).unwrap(), want);
        assert_eq!(PlantParams::default().kind(), DEFAULT_KIND);
        assert!(PlantParams::KINDS.contains(&DEFAULT_KIND));
    }

    /// An unknown kind, an unknown field, a wrong type and a non-object are refused by
    /// serde's own messages, naming the kinds or the fields.
    #[test]
    fn errors_name_what_is_wrong() {
        let e = parse(r#"{ "kind": "turbine" }"#).unwrap_err();
        assert!(e.contains("unknown variant `turbine`"), "{e}");
        assert!(e.contains("`pmdc`"), "{e}");
        let e = parse(r#"{ "ra_ohm": 1 }"#).unwrap_err();
        assert!(e.contains("unknown field `ra_ohm`"), "{e}");
        let e = parse(r#"{ "kind": "pmdc", "ra": "one" }"#).unwrap_err();
        assert!(e.contains("invalid type: string \"one\""), "{e}");
        let e = parse("3").unwrap_err();
        assert!(
            e.contains("an object tagged by `kind` (default `pmdc`)"),
            "{e}"
        );
        let e = parse(r#"{ "kind": 3 }"#).unwrap_err();
        assert!(e.contains("invalid type"), "{e}");
    }

    /// The schema's PMDC branch does not require `kind` and names its default; every other
    /// requirement is the derived one.
    #[test]
    fn the_schema_makes_the_kind_optional_for_the_pmdc_only() {
        let s = schemars::schema_for!(PlantParams).to_value();
        let branches = s["oneOf"].as_array().unwrap();
        assert_eq!(branches.len(), PlantParams::KINDS.len());
        for b in branches {
            let kind = b["properties"]["kind"]["const"].as_str().unwrap();
            let required = b["required"].as_array().unwrap();
            let optional = !required.iter().any(|r| r == "kind");
            assert_eq!(optional, kind == DEFAULT_KIND, "{kind}: {required:?}");
            assert_eq!(
                b["properties"]["kind"].get("default").is_some(),
                kind == DEFAULT_KIND
            );
        }
    }
}
