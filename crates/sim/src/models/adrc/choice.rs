//! What the block registry (`blocks!` in [`super`]) derives for the simulation: the
//! validated choices [`Tracking`], [`Law`] and [`Observer`], and their dispatch — one
//! `match` each, static and inlined (no `dyn` in the loop): the f64 methods the
//! controller runs, and the generic ones (`…_of`) the code generators trace.

use super::block::{Block, Constant, LawBlock, ObserverBlock, Parameter, TrackingBlock};
use super::*;
use crate::num::Real;

/// The registry's consumer: per kind, the validated choice, its dispatch macro
/// (`with_…!(value, b => body)`: `body` with `b` bound to the concrete block) and the
/// methods every kind has.
macro_rules! block_enums {
    ($d:tt $(
        $(#[$doc:meta])* $choice:ident: $kind_trait:ident, $with:ident;
        $spec:ident = $spec_doc:literal {
            $( $(#[$attr:meta])* $variant:ident => $kind:literal, $model:ident, $params:ident; )+
        }
    )+) => { $(
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub enum $choice {
            $( $(#[$attr])* $variant($model), )+
        }

        /// Call `$body` with `$b` bound to the concrete block inside `$value`.
        macro_rules! $with {
            ($d value:expr, $d b:ident => $d body:expr) => {
                match $d value {
                    $( $choice::$variant($d b) => $d body, )+
                }
            };
        }

        impl $choice {
            /// Every kind, in the registry's order (as written in configs).
            pub const KINDS: &'static [&'static str] = &[$($kind),+];

            /// Its kind, as written in configs.
            pub fn kind(&self) -> &'static str {
                match self {
                    $( $choice::$variant(_) => $kind, )+
                }
            }

            /// Display name ([`Block::NAME`]).
            pub fn name(&self) -> &'static str {
                match self {
                    $( $choice::$variant(_) => <$model as Block>::NAME, )+
                }
            }

            /// Its parameters by config name, value and unit ([`Block::parameters`]).
            pub fn parameters(&self) -> Vec<Parameter> {
                $with!(self, b => Block::parameters(b))
            }

            /// The constants of its generated code ([`Block::constants`]).
            pub fn constants(&self) -> Vec<Constant> {
                $with!(self, b => Block::constants(b))
            }

            /// The same kind of block with each parameter set to `value(name, current)`,
            /// validated as a config's block is: what editing the block's fields in a
            /// config and validating it again gives, without the config (a tuner's
            /// candidate on a validated loop). `|_, v| v` gives the block back.
            pub fn with_parameters(
                &self,
                value: impl Fn(&'static str, f64) -> f64,
            ) -> Result<Self, Vec<crate::ParamError>> {
                match self {
                    $( $choice::$variant(b) => {
                        let params: $params = rebuilt(Block::parameters(b), value)?;
                        <$model as Block>::validate(&params).map($choice::$variant)
                    } )+
                }
            }

            /// One block of every registered kind, built from its [`Block::EXAMPLE`] (for
            /// the tests that run every block; panics if an example breaks a rule, which
            /// the registry's test rules out).
            pub fn examples() -> Vec<Self> {
                vec![$(
                    $choice::$variant(
                        <$model as Block>::validate(&<$model as Block>::EXAMPLE)
                            .expect(concat!("the example of `", $kind, "` is valid")),
                    ),
                )+]
            }
        }
    )+ };
}
super::blocks!(block_enums $);

/// A block's config parameters `P` from its [`Block::parameters`] (every field of `P`, by
/// its config name), each set to `value(name, current)`: read by serde as a config's
/// fields are, from the pairs themselves (no JSON).
fn rebuilt<P: serde::de::DeserializeOwned>(
    current: Vec<Parameter>,
    value: impl Fn(&'static str, f64) -> f64,
) -> Result<P, Vec<crate::ParamError>> {
    use serde::de::value::{Error, MapDeserializer};
    let pairs = current
        .into_iter()
        .map(|p| (p.name, value(p.name, p.value)));
    P::deserialize(MapDeserializer::<_, Error>::new(pairs)).map_err(|_| {
        // `tests::parameters_rebuild_every_block` rules this out for every registered block
        vec![crate::ParamError {
            name: "parameters",
            value: f64::NAN,
            rule: "the block's parameter list does not rebuild its config (a registry bug)",
        }]
    })
}

impl Tracking {
    /// What its `deriv` computes, for the generated code's comment.
    pub fn deriv_doc(&self) -> &'static str {
        fn of<B: TrackingBlock>(_: &B) -> &'static str {
            B::DERIV_DOC
        }
        with_tracking!(self, b => of(b))
    }

    /// What its `reference` computes, for the generated code's comment.
    pub fn reference_doc(&self) -> &'static str {
        fn of<B: TrackingBlock>(_: &B) -> &'static str {
            B::REFERENCE_DOC
        }
        with_tracking!(self, b => of(b))
    }

    /// The state's time derivative for set-point `r`, each constant read as `k(name,
    /// value)` ([`TrackingBlock::deriv`]).
    #[inline(always)]
    pub fn deriv_of<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        x: &[T; 2],
        r: T,
    ) -> [T; 2] {
        with_tracking!(self, b => TrackingBlock::deriv(b, k, x, r))
    }

    /// The reference `[v1, v2]` in state `x` for set-point `r`
    /// ([`TrackingBlock::reference`]).
    #[inline(always)]
    pub fn reference_of<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        x: &[T; 2],
        r: T,
    ) -> [T; 2] {
        with_tracking!(self, b => TrackingBlock::reference(b, k, x, r))
    }

    /// The state's time derivative for set-point `r`.
    #[inline(always)]
    pub fn deriv(&self, x: &[f64; 2], r: f64) -> [f64; 2] {
        self.deriv_of(|_, v| v, x, r)
    }

    /// (v1, v2) held in state `x`, for set-point `r`.
    #[inline(always)]
    pub fn reference(&self, x: &[f64; 2], r: f64) -> (f64, f64) {
        let [v1, v2] = self.reference_of(|_, v| v, x, r);
        (v1, v2)
    }
}

impl Law {
    /// What its `u0` computes, for the generated code's comment.
    pub fn doc(&self) -> &'static str {
        fn of<B: LawBlock>(_: &B) -> &'static str {
            B::DOC
        }
        with_law!(self, b => of(b))
    }

    /// The nominal control u0, each constant read as `k(name, value)` ([`LawBlock::u0`]).
    #[inline(always)]
    pub fn u0_of<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        e0: T,
        e1: T,
        integral: T,
    ) -> T {
        with_law!(self, b => LawBlock::u0(b, k, e0, e1, integral))
    }

    /// The nominal control u0 from e0 = v1 − z1, e1 = v2 − z2 and I = ∫e0 dt.
    #[inline(always)]
    pub fn u0(&self, e0: f64, e1: f64, integral: f64) -> f64 {
        self.u0_of(|_, v| v, e0, e1, integral)
    }
}

impl Observer {
    /// What its `deriv` computes, for the generated code's comment.
    pub fn doc(&self) -> &'static str {
        fn of<B: ObserverBlock>(_: &B) -> &'static str {
            B::DOC
        }
        with_observer!(self, b => of(b))
    }

    /// z', each constant read as `k(name, value)` ([`ObserverBlock::deriv`]).
    #[inline(always)]
    pub fn deriv_of<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        z: &[T; 3],
        y: T,
        u: T,
        b0: T,
    ) -> [T; 3] {
        with_observer!(self, b => ObserverBlock::deriv(b, k, z, y, u, b0))
    }

    /// z' for measurement `y`, applied control `u` and input gain `b0`.
    #[inline(always)]
    pub fn deriv(&self, z: &[f64; 3], y: f64, u: f64, b0: f64) -> [f64; 3] {
        self.deriv_of(|_, v| v, z, y, u, b0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    /// Every constant a block's f64 computation reads, by name and value.
    fn reads(f: impl FnOnce(&dyn Fn(&'static str, f64) -> f64)) -> Vec<(&'static str, f64)> {
        let seen = RefCell::new(Vec::new());
        f(&|n, v| {
            seen.borrow_mut().push((n, v));
            v
        });
        seen.into_inner()
    }

    /// The f64 block reads exactly the constants the generated code defines, with the
    /// values it writes (so the export's constants are what the simulation computes
    /// with), under the kind's prefix; every example is valid and every kind unique.
    #[test]
    fn every_block_reads_its_listed_constants() {
        fn check(kind: &str, prefix: &str, listed: Vec<Constant>, read: Vec<(&str, f64)>) {
            for (n, v) in &read {
                let c = listed.iter().find(|c| c.name == *n);
                let c = c.unwrap_or_else(|| panic!("{kind}: `{n}` is read but not listed"));
                assert_eq!(c.value.to_bits(), v.to_bits(), "{kind}: {n}");
            }
            for c in &listed {
                assert!(c.name.starts_with(prefix), "{kind}: {}", c.name);
                assert!(
                    read.iter().any(|(n, _)| *n == c.name),
                    "{kind}: `{}` is listed but never read",
                    c.name
                );
            }
        }
        let (x, z) = ([0.3, -0.2], [0.1, 0.2, -0.3]);
        for t in Tracking::examples() {
            let read = reads(|k| {
                t.deriv_of(k, &x, 1.0);
                t.reference_of(k, &x, 1.0);
            });
            check(t.kind(), "td_", t.constants(), read);
        }
        for l in Law::examples() {
            let read = reads(|k| {
                l.u0_of(k, 0.1, -0.2, 0.3);
            });
            check(l.kind(), "law_", l.constants(), read);
        }
        for o in Observer::examples() {
            let read = reads(|k| {
                o.deriv_of(k, &z, 0.5, 1.0, 2.0);
            });
            check(o.kind(), "eso_", o.constants(), read);
        }
        for kinds in [Tracking::KINDS, Law::KINDS, Observer::KINDS] {
            for (i, k) in kinds.iter().enumerate() {
                assert!(!kinds[..i].contains(k), "{k} twice");
            }
        }
    }

    /// `with_parameters` is what editing a block's fields in a config and validating it
    /// gives (the config path: `…Spec` from JSON, `build`), for every registered block,
    /// with each parameter in turn scaled (accepted or refused alike, with the same
    /// problems) and with none changed (the block itself).
    #[test]
    fn parameters_rebuild_every_block() {
        use crate::control_spec::{LawSpec, ObserverSpec, TrackingSpec};
        use serde::de::DeserializeOwned;
        use std::fmt::Debug;

        fn config<S: DeserializeOwned>(kind: &str, p: &[Parameter], set: (&str, f64)) -> S {
            let mut doc = serde_json::json!({ "kind": kind });
            for q in p {
                let v = if q.name == set.0 { set.1 } else { q.value };
                doc[q.name] = serde_json::json!(v);
            }
            serde_json::from_value(doc).expect("a block's parameters are its config's fields")
        }
        fn check<B: PartialEq + Debug>(
            kind: &str,
            block: &B,
            p: Vec<Parameter>,
            rebuild: impl Fn(&dyn Fn(&'static str, f64) -> f64) -> Result<B, Vec<crate::ParamError>>,
            built: impl Fn((&str, f64)) -> Result<B, Vec<crate::ParamError>>,
        ) -> [usize; 2] {
            assert_eq!(rebuild(&|_, v| v).as_ref(), Ok(block), "{kind}");
            let mut outcomes = [0; 2]; // accepted, refused
            for q in &p {
                for f in [1.5, 0.25, -1.0, 0.0] {
                    let v = q.value * f;
                    let ours = rebuild(&|n, x| if n == q.name { v } else { x });
                    outcomes[usize::from(ours.is_err())] += 1;
                    assert_eq!(ours, built((q.name, v)), "{kind}.{} = {v}", q.name);
                }
            }
            outcomes
        }
        let mut outcomes = Vec::new();
        for t in Tracking::examples() {
            let p = t.parameters();
            outcomes.push(check(
                t.kind(),
                &t,
                p.clone(),
                |v| t.with_parameters(v),
                |s| config::<TrackingSpec>(t.kind(), &p, s).build(),
            ));
        }
        for l in Law::examples() {
            let p = l.parameters();
            outcomes.push(check(
                l.kind(),
                &l,
                p.clone(),
                |v| l.with_parameters(v),
                |s| config::<LawSpec>(l.kind(), &p, s).build(),
            ));
        }
        for o in Observer::examples() {
            let p = o.parameters();
            outcomes.push(check(
                o.kind(),
                &o,
                p.clone(),
                |v| o.with_parameters(v),
                |s| config::<ObserverSpec>(o.kind(), &p, s).build(),
            ));
        }
        let [accepted, refused] = outcomes
            .iter()
            .fold([0, 0], |a, o| [a[0] + o[0], a[1] + o[1]]);
        assert!(
            accepted > 20 && refused > 20,
            "{accepted} accepted, {refused} refused"
        );
    }
}
