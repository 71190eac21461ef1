//! What every controller block is ([`Block`]) and what each kind of block computes
//! ([`TrackingBlock`], [`LawBlock`], [`ObserverBlock`]): the traits a block's own file
//! implements, from which the registry (`blocks!` in [`super`]) derives the rest.
//!
//! A block's computation is written once, generic over the number type ([`Real`]), and
//! reads each of its constants as `k(name, value)`: the f64 block passes `|_, v| v` (the
//! value itself, folded away by the compiler), the code generators pass a closure that
//! returns the generated code's constant `name` (`sond export`'s tracer). The constants
//! are the block's [`Block::constants`], under the names the generated code gives them:
//! `td_…` for a tracking differentiator, `law_…` for a nominal law, `eso_…` for an
//! observer (unique across the controller's blocks).
//!
//! Every per-candidate value must be read through `k`, never from `self` directly: the
//! batch closed loop (`simulation/batch/control.rs`) runs a block of the first candidate
//! and hands each lane its own candidate's values through `k` (a tape gathered once per
//! batch), so a value read from `self` would give every lane the first candidate's.
//! (`tests/suite/control_batch.rs` in sim catches it: each candidate has its own gains.)

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::ParamError;
use crate::num::Real;
use crate::plant::Signals;

/// The unit of a block's parameter: a fixed one, or the plant's (y's, ÿ's), which differs
/// from plant to plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// A unit written in ASCII (`rad/s`, `1/s^2`; `-` where dimensionless or unstated).
    Fixed(&'static str),
    /// The unit of y, the plant's output ([`Signals::output_unit`]).
    Output,
    /// The unit of ÿ ([`Signals::accel_unit`]).
    Accel,
}

impl Unit {
    /// The unit for a plant with signals `s`, as the docs write it (`rad/s³`).
    pub fn of(self, s: &Signals) -> &'static str {
        match self {
            Unit::Fixed(u) => u,
            Unit::Output => s.output_unit,
            Unit::Accel => s.accel_unit,
        }
    }
}

/// One parameter of a block, as the config names it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Its field in the block's config object (`k11`).
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// Its unit.
    pub unit: Unit,
}

/// One constant a block's computation reads: what the generated code defines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Constant {
    /// Its name in the generated code (`law_k11`, `td_scale`).
    pub name: &'static str,
    /// Its value, derived as the f64 block derives it.
    pub value: f64,
    /// How it comes from the parameters, for the comment beside it (`3*omega_o`).
    pub from: &'static str,
}

/// What every controller block is, whatever its kind.
pub trait Block: Copy + PartialEq + std::fmt::Debug {
    /// Its parameters as written in a config (a plain serde struct, `deny_unknown_fields`;
    /// its doc comments are the config schema's descriptions).
    type Params: Copy
        + PartialEq
        + std::fmt::Debug
        + Serialize
        + DeserializeOwned
        + schemars::JsonSchema;

    /// Display name, as in the tables and the default label (`INLSEF`).
    const NAME: &'static str;

    /// A valid parameter set (the paper's where it gives one), for the tests that run
    /// every registered block.
    const EXAMPLE: Self::Params;

    /// Every rule `p` breaks (names as in the config).
    fn problems(p: &Self::Params) -> Vec<ParamError>;

    /// The validated block, or every rule `p` breaks.
    fn validate(p: &Self::Params) -> Result<Self, Vec<ParamError>>;

    /// Its parameters by config name, value and unit, in the config's order.
    fn parameters(&self) -> Vec<Parameter>;

    /// The constants its computation reads (see the module's documentation), in the
    /// order the generated code lists them.
    fn constants(&self) -> Vec<Constant>;
}

/// A tracking differentiator on the set-point: state `x = [td1, td2]`, output the
/// reference `(v1, v2)`.
pub trait TrackingBlock: Block {
    /// What `deriv` computes, in ASCII, for the generated code's comment.
    const DERIV_DOC: &'static str;
    /// What `reference` computes, likewise.
    const REFERENCE_DOC: &'static str;

    /// The state's time derivative for set-point `r`.
    fn deriv<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, x: &[T; 2], r: T) -> [T; 2];

    /// The reference `[v1, v2]` held in state `x`, for set-point `r`.
    fn reference<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, x: &[T; 2], r: T) -> [T; 2];
}

/// A nominal control law `u0(e0, e1, I)`, with `e0 = v1 − z1`, `e1 = v2 − z2` and
/// `I = ∫e0 dt`.
pub trait LawBlock: Block {
    /// What `u0` computes, in ASCII, for the generated code's comment.
    const DOC: &'static str;

    /// The nominal control u0.
    fn u0<T: Real>(&self, k: impl Fn(&'static str, f64) -> T, e0: T, e1: T, integral: T) -> T;
}

/// An extended state observer: state `z = [z1, z2, z3]`, driven by the measurement `y`,
/// the applied control `u` and the input gain `b0`.
pub trait ObserverBlock: Block {
    /// What `deriv` computes, in ASCII, for the generated code's comment.
    const DOC: &'static str;

    /// z'.
    fn deriv<T: Real>(
        &self,
        k: impl Fn(&'static str, f64) -> T,
        z: &[T; 3],
        y: T,
        u: T,
        b0: T,
    ) -> [T; 3];
}

/// `Parameter` rows from `(name, value, unit)`.
pub(crate) fn parameters<const N: usize>(rows: [(&'static str, f64, Unit); N]) -> Vec<Parameter> {
    rows.into_iter()
        .map(|(name, value, unit)| Parameter { name, value, unit })
        .collect()
}

/// `Constant` rows from `(name, value, from)`.
pub(crate) fn constants<const N: usize>(
    rows: [(&'static str, f64, &'static str); N],
) -> Vec<Constant> {
    rows.into_iter()
        .map(|(name, value, from)| Constant { name, value, from })
        .collect()
}

/// `Ok(block)` if `p` breaks no rule, else every rule it breaks: a block's
/// [`Block::validate`] from its `problems` and its constructor.
pub(crate) fn validated<P, B>(
    p: &P,
    problems: impl Fn(&P) -> Vec<ParamError>,
    new: impl Fn(P) -> Result<B, ParamError>,
) -> Result<B, Vec<ParamError>>
where
    P: Copy,
{
    new(*p).map_err(|e| {
        // the constructor's own error if `problems` (which should list it) missed it, so
        // that a refusal never comes back without a reason
        let all = problems(p);
        if all.is_empty() {
            vec![e]
        } else {
            all
        }
    })
}
