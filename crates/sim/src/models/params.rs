//! Named access to a method's parameters, for tuning: which parameters a method has,
//! read one by name, set one by name, and build the validated method.

use crate::error::ParamError;
use crate::scenario::Method;
use crate::spec::MethodParams;

/// Named access and the builders, from the registry ([`crate::differentiator`]'s table).
macro_rules! named_params {
    ($d:tt $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident, $params:ident,
        [$($field:ident),+] , $shape:ident $(($law:ident))? ;)+) => {
        impl MethodParams {
            /// Every kind in the registry with its parameter names, in config order, and
            /// whether it is a discrete-time filter run in sampled-data mode only.
            pub const KINDS: &'static [(&'static str, &'static [&'static str], bool)] =
                &[$( ($kind, &[$(stringify!($field)),+], named_params!(@at $shape)), )+];

            /// The method's kind, as written in configs (`"sond"`).
            pub fn kind(&self) -> &'static str {
                match self { $( MethodParams::$variant(_) => $kind, )+ }
            }

            /// The method's display name, as in tables (`"SOND"`).
            pub fn name(&self) -> &'static str {
                match self {
                    $( MethodParams::$variant(_) => <crate::differentiator::$model as crate::Differentiator>::NAME, )+
                }
            }

            /// The names of the method's parameters, in config order.
            pub fn names(&self) -> &'static [&'static str] {
                match self { $( MethodParams::$variant(_) => &[$(stringify!($field)),+], )+ }
            }

            /// The value of parameter `name`, if the method has it.
            pub fn get(&self, name: &str) -> Option<f64> {
                match self {
                    $( MethodParams::$variant(p) => match name {
                        $( stringify!($field) => Some(p.$field), )+
                        _ => None,
                    }, )+
                }
            }

            /// Set parameter `name`; `false` if the method has no such parameter.
            pub fn set(&mut self, name: &str, value: f64) -> bool {
                match self {
                    $( MethodParams::$variant(p) => match name {
                        $( stringify!($field) => { p.$field = value; true } )+
                        _ => false,
                    }, )+
                }
            }

            /// Validate and build the method for a run at sample period `ts` (`None`: a
            /// continuous-time run, where a discrete-time filter is refused).
            pub fn build_at(&self, ts: Option<f64>) -> Result<Method, ParamError> {
                match self {
                    $( MethodParams::$variant(p) => {
                        named_params!(@new $model, p, ts, $shape).map(Method::$variant)
                    } )+
                }
            }

            /// Every rule the parameters break for a run at `ts` (empty when
            /// [`MethodParams::build_at`] succeeds).
            pub fn problems_at(&self, ts: Option<f64>) -> Vec<ParamError> {
                match self {
                    $( MethodParams::$variant(p) => named_params!(@problems $model, p, ts, $shape), )+
                }
            }

            /// The unit of parameter `name` of method `kind` as the exported CSV writes it
            /// (each method's `UNITS`; `-` for a dimensionless or unknown one).
            pub fn unit_of(kind: &str, name: &str) -> &'static str {
                Self::units_of(kind)
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map_or("-", |(_, u)| *u)
            }

            /// Method `kind`'s `UNITS` (empty for an unknown kind).
            pub fn units_of(kind: &str) -> &'static [(&'static str, &'static str)] {
                match kind {
                    $( $kind => crate::differentiator::$params::UNITS, )+
                    _ => &[],
                }
            }

            /// Whether the method is a discrete-time filter designed for one sample period.
            pub fn needs_sample_period(&self) -> bool {
                match self { $( MethodParams::$variant(_) => named_params!(@at $shape), )+ }
            }
        }
    };
    (@new $model:ident, $p:ident, $ts:ident, law) => { crate::differentiator::$model::new(*$p) };
    (@new $model:ident, $p:ident, $ts:ident, ts) => {
        match $ts {
            Some(ts) => crate::differentiator::$model::new(*$p, ts),
            None => Err(NEEDS_SAMPLED),
        }
    };
    (@problems $model:ident, $p:ident, $ts:ident, law) => { crate::differentiator::$model::problems($p) };
    (@problems $model:ident, $p:ident, $ts:ident, ts) => {
        match $ts {
            Some(ts) => crate::differentiator::$model::problems($p, ts),
            None => vec![NEEDS_SAMPLED],
        }
    };
    (@at law) => { false };
    (@at ts) => { true };
}

/// A discrete-time filter asked for outside sampled-data mode.
const NEEDS_SAMPLED: ParamError = ParamError {
    name: "kind",
    value: f64::NAN,
    rule: "is a discrete-time filter, designed for one sample period: it runs only in \
           sampled-data mode (\"mode\": {\"kind\": \"sampled\", \"ts\": …})",
};

impl MethodParams {
    /// How many models' work one run of this method counts as, for the resource limits:
    /// 1, but an FIR counts as taps/16 (two multiply-adds per tap and sample, against the
    /// few dozen operations of an ODE method's step), at sample period `ts`.
    pub fn work_weight(&self, ts: Option<f64>) -> f64 {
        match (self, ts) {
            (MethodParams::Savgol(p), Some(ts)) if ts > 0.0 => {
                let taps = p.taps(ts);
                if taps.is_finite() {
                    (taps / 16.0).max(1.0)
                } else {
                    f64::INFINITY
                }
            }
            _ => 1.0,
        }
    }

    /// Validate and build a method that does not need a sample period (see
    /// [`MethodParams::build_at`]).
    pub fn build(&self) -> Result<Method, ParamError> {
        self.build_at(None)
    }

    /// Every rule broken in a continuous-time run (see [`MethodParams::problems_at`]).
    pub fn problems(&self) -> Vec<ParamError> {
        self.problems_at(None)
    }
}

crate::differentiator::differentiators!(named_params $);

impl MethodParams {
    /// Every parameter with its value, in config order.
    pub fn values(&self) -> Vec<(&'static str, f64)> {
        self.names()
            .iter()
            .map(|n| {
                (
                    *n,
                    self.get(n)
                        .expect("names() lists only parameters get() knows"),
                )
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::SondParams;

    /// Every unit a method lists names one of its parameters (a misspelt name would
    /// print `-` silently).
    #[test]
    fn every_listed_unit_is_of_a_parameter() {
        for (kind, names, _) in MethodParams::KINDS {
            for (name, unit) in MethodParams::units_of(kind) {
                assert!(
                    names.contains(name),
                    "{kind}: unit of `{name}`, not a parameter"
                );
                assert_eq!(MethodParams::unit_of(kind, name), *unit);
            }
        }
        assert_eq!(MethodParams::unit_of("sond", "rho"), "rad/s");
        assert_eq!(MethodParams::unit_of("sond", "a"), "-");
    }

    #[test]
    fn every_named_parameter_round_trips() {
        let mut m = MethodParams::Sond(SondParams::PAPER);
        for (i, name) in m.names().iter().enumerate() {
            assert!(m.set(name, 0.5 + i as f64));
            assert_eq!(m.get(name), Some(0.5 + i as f64));
        }
        assert!(!m.set("gamma", 1.0));
        assert_eq!(m.get("gamma"), None);
        assert_eq!(m.values().len(), m.names().len());
        assert!(m.build().is_ok());
        m.set("a", 2.0);
        assert_eq!(m.build().unwrap_err().name, "a");
    }

    /// The registry's kinds and fields are serde's: `{"kind": k, each field: 1}` parses
    /// as the variant whose `kind()` is `k` and serialises back with the same tag and
    /// fields, for every line of the table.
    #[test]
    fn every_registered_kind_is_its_config_kind() {
        assert_eq!(MethodParams::KINDS.len(), 11);
        for (kind, fields, sampled) in MethodParams::KINDS {
            let body: Vec<String> = fields.iter().map(|f| format!("\"{f}\": 1")).collect();
            let text = format!("{{\"kind\": \"{kind}\", {}}}", body.join(", "));
            let m: MethodParams =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(m.kind(), *kind);
            assert_eq!(m.names(), *fields);
            assert_eq!(m.needs_sample_period(), *sampled);
            let back = serde_json::to_value(&m).unwrap();
            assert_eq!(back["kind"], *kind);
            assert_eq!(back.as_object().unwrap().len(), fields.len() + 1);
        }
    }

    /// The names match the serde field names: a config written from `values()` parses.
    #[test]
    fn names_are_the_config_field_names() {
        let cfg = |kind: &str, fields: &[(&str, f64)]| {
            let body: Vec<String> = fields
                .iter()
                .map(|(n, v)| format!("\"{n}\": {v}"))
                .collect();
            format!("{{\"kind\": \"{kind}\", {}}}", body.join(", "))
        };
        let all: Vec<MethodParams> =
            serde_json::from_str(include_str!("../../../../configs/paper/case1.json"))
                .map(|v: serde_json::Value| {
                    v["methods"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|m| serde_json::from_value(m["method"].clone()).unwrap())
                        .collect()
                })
                .unwrap();
        assert!(all.len() >= 6);
        for m in all {
            let text = cfg(m.kind(), &m.values());
            let back: MethodParams =
                serde_json::from_str(&text).unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!(back, m);
        }
    }
}
