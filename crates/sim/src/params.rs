//! Named access to a method's parameters, for tuning: which parameters a method has,
//! read one by name, set one by name, and build the validated method.

use crate::differentiator::{Sond, SondParams};
use crate::error::ParamError;
use crate::scenario::Method;
use crate::spec::MethodParams;

impl MethodParams {
    /// The method's kind, as written in configs (`"sond"`).
    pub fn kind(&self) -> &'static str {
        match self {
            MethodParams::Sond(_) => "sond",
        }
    }

    /// The names of the method's parameters, in config order.
    pub fn names(&self) -> &'static [&'static str] {
        match self {
            MethodParams::Sond(_) => &["a", "b", "c", "rho"],
        }
    }

    /// The value of parameter `name`, if the method has it.
    pub fn get(&self, name: &str) -> Option<f64> {
        match self {
            MethodParams::Sond(p) => match name {
                "a" => Some(p.a),
                "b" => Some(p.b),
                "c" => Some(p.c),
                "rho" => Some(p.rho),
                _ => None,
            },
        }
    }

    /// Set parameter `name`; `false` if the method has no such parameter.
    pub fn set(&mut self, name: &str, value: f64) -> bool {
        let slot = match self {
            MethodParams::Sond(SondParams { a, b, c, rho }) => match name {
                "a" => a,
                "b" => b,
                "c" => c,
                "rho" => rho,
                _ => return false,
            },
        };
        *slot = value;
        true
    }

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

    /// Validate and build the method.
    pub fn build(&self) -> Result<Method, ParamError> {
        match self {
            MethodParams::Sond(p) => Sond::new(*p).map(Method::Sond),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
