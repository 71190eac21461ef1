//! ADRC building blocks: tracking differentiators, nominal laws (INLSEF, NLSEF, PD),
//! extended state observers (SMESO, LESO) and the control law `u = (u0 − z3)/b0`.
//!
//! Each block is a plain serde parameter struct and a validated value built from it that
//! implements [`Block`] and its kind's trait ([`TrackingBlock`], [`LawBlock`] or
//! [`ObserverBlock`]: its computation, written once over [`crate::num::Real`], its
//! parameters' units and its generated code's constants and comments); [`Controller`]
//! composes one of each kind into one pure block that [`crate::closed_loop`] runs.
//!
//! A new block goes in its own file here (its parameters, its validated value, the two
//! trait impls), with its `mod`/`pub use` lines below and one line in the registry
//! (`blocks!` below), from which follow the validated choice ([`Tracking`], [`Law`],
//! [`Observer`]) with its dispatch (`choice.rs`), the config's tagged choice
//! (`control_spec::{TrackingSpec, LawSpec, ObserverSpec}`, so the config schema) with its
//! validation, and the block's export (`sond export`: its parameters, units, constants and
//! traced code).

mod block;
mod choice;
mod control_law;
mod controller;
mod han_td;
mod inlsef;
mod leso;
mod linear_td;
mod nlsef;
mod no_td;
mod pd;
mod smeso;
mod sond_td;

/// The SOND as a tracking block: the differentiator's own model (its [`TrackingBlock`] impl
/// is in `sond_td.rs`); the linear TD's parameters (its block is [`LinearTracking`]).
pub use crate::differentiator::{LinearTdParams, Sond, SondParams};
pub use block::{Block, Constant, LawBlock, ObserverBlock, Parameter, TrackingBlock, Unit};
pub use choice::{Law, Observer, Tracking};
pub use control_law::{control_law, control_law_of};
pub use controller::{generic, Controller, ControllerState, Gains, CONTROLLER_STATES};
pub use han_td::{han_deriv, HanTdParams};
pub use inlsef::{inlsef_u0, Inlsef, InlsefParams};
pub use leso::{leso_deriv, Leso, LesoParams};
pub use linear_td::LinearTracking;
pub use nlsef::{nlsef_u0, Nlsef, NlsefParams};
pub use no_td::{NoTd, NoTdParams};
pub use pd::{pd_u0, PdParams};
pub use smeso::{smeso_deriv, smeso_g, Smeso, SmesoParams};

/// The registry of controller blocks, the one list of them, by kind: for each kind its
/// validated choice (with its doc comment), the trait its blocks implement, the dispatch
/// macro `choice.rs` defines, and its config choice with the config schema's description
/// of it; then each line a variant of both choices (its doc comment is the config
/// schema's description of the kind), its config `kind`, its validated type and its
/// parameter type (in this module).
///
/// A new block is its own file here, its `mod`/`pub use` lines above and one line here.
/// Each consumer is a macro that takes the table: `blocks!(consumer $)` (the `$` lets a
/// consumer define a macro of its own). What it derives: [`Tracking`], [`Law`],
/// [`Observer`] and their dispatch (`choice.rs`), and the config's `TrackingSpec`,
/// `LawSpec`, `ObserverSpec` with their validation (`config/control_spec.rs`).
macro_rules! blocks {
    ($consumer:ident $d:tt) => {
        $consumer! { $d
            /// A validated tracking differentiator on the set-point.
            Tracking: TrackingBlock, with_tracking;
            TrackingSpec = "A tracking differentiator, tagged by `kind`." {
                /// The SOND.
                Sond => "sond", Sond, SondParams;
                /// Han's TD.
                Han => "han", HanTdParams, HanTdParams;
                /// None: v1 = r, v2 = 0.
                None => "none", NoTd, NoTdParams;
                /// A linear second-order TD: v1' = v2, v2' = ωn²·(r − v1) − 2ζωn·v2.
                Linear => "linear", LinearTracking, LinearTdParams;
            }
            /// A validated nominal control law u0(e0, e1, I).
            Law: LawBlock, with_law;
            LawSpec = "A nominal control law, tagged by `kind`." {
                /// The paper's INLSEF.
                Inlsef => "inlsef", Inlsef, InlsefParams;
                /// Han's NLSEF.
                Nlsef => "nlsef", Nlsef, NlsefParams;
                /// Linear PD by bandwidth.
                Pd => "pd", PdParams, PdParams;
            }
            /// A validated extended state observer.
            Observer: ObserverBlock, with_observer;
            ObserverSpec = "An extended state observer, tagged by `kind`." {
                /// The paper's SMESO.
                Smeso => "smeso", Smeso, SmesoParams;
                /// The linear ESO.
                Leso => "leso", Leso, LesoParams;
            }
        }
    };
}
pub(crate) use blocks;
