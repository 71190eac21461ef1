//! Controllers stepped in lockstep: several candidate controllers of the same block kinds
//! on one closed loop (plant, inputs, mode), the loop's own code (`closed_loop`'s `On::lanes`) on SIMD
//! lanes, one candidate per lane.
//!
//! Each block's computation reads its constants as `k(name, value)` ([`crate::adrc::Block`]);
//! here `k` returns a lane of the candidates' values. They are gathered once per batch,
//! before the time loop: each block function is run once per candidate on lanes with a
//! closure that records what it reads, in order (on lanes both arms of every branch run,
//! so the order does not depend on the data), and the recording of each position becomes
//! a lane ([`Tape`]); in the loop `k` returns the tape's next lane (a counter, no names
//! compared: a debug build checks the name). Candidates whose blocks read different
//! constants (another kind, an actuator limit or none) are not put in one batch.

use std::cell::{Cell, RefCell};

use super::Simd;
use crate::adrc::{Controller, Gains};
use crate::closed_loop::{outcome, ClosedLoop, On};
use crate::control_metrics::{ControlAccumulator, ControlMetrics};
use crate::error::SimError;
use crate::lanes::{Lane, MAX_LANES};
use crate::plant::{OnPlant, Plant, WithPlant};

/// The most constants one block function may read to run in a batch (the INLSEF's 12
/// are the most today); a block reading more goes through the scalar path.
const MAX_READS: usize = 16;

/// The widest kernel's lanes.
const WIDEST: usize = 16;

/// The constants one block function reads, in the order it reads them, each a lane of
/// the candidates' values.
#[derive(Clone, Copy)]
struct Tape<T> {
    vals: [T; MAX_READS],
    names: [&'static str; MAX_READS],
    len: usize,
}

impl<T: Lane> Tape<T> {
    /// What `read` (one block function of a candidate, run on lanes with the `k` given)
    /// reads, for each of the `T::LANES` candidates `c`; `None` if they read different
    /// constants or more than [`MAX_READS`].
    fn record(
        c: &[Controller],
        read: impl Fn(&Controller, &dyn Fn(&'static str, f64) -> T),
    ) -> Option<Self> {
        let reads: Vec<Vec<(&'static str, f64)>> = c
            .iter()
            .map(|ctl| {
                let seen = RefCell::new(Vec::new());
                read(ctl, &|name, v| {
                    seen.borrow_mut().push((name, v));
                    T::splat(v)
                });
                seen.into_inner()
            })
            .collect();
        let first = &reads[0];
        let same = |r: &Vec<(&str, f64)>| {
            r.len() == first.len() && r.iter().zip(first).all(|(a, b)| a.0 == b.0)
        };
        if first.len() > MAX_READS || !reads.iter().all(same) {
            return None;
        }
        let mut names = [""; MAX_READS];
        let mut vals = [T::splat(0.0); MAX_READS];
        for (i, &(name, _)) in first.iter().enumerate() {
            names[i] = name;
            let mut lane = [0.0; MAX_LANES];
            for (j, r) in reads.iter().enumerate() {
                lane[j] = r[i].1;
            }
            vals[i] = T::load(&lane);
        }
        Some(Tape {
            vals,
            names,
            len: first.len(),
        })
    }

    /// The `k` of the block function recorded: each call the next constant.
    #[inline(always)]
    fn reader(&self) -> impl Fn(&'static str, f64) -> T + '_ {
        let next = Cell::new(0);
        move |name, _| {
            let i = next.get();
            next.set(i + 1);
            debug_assert!(
                i < self.len && self.names[i] == name,
                "`{name}` read out of order"
            );
            self.vals[i]
        }
    }
}

/// The gains of `T::LANES` candidates of the same block kinds, one per lane.
struct LaneGains<T> {
    ctl: Controller,
    tracking: Tape<T>,
    reference: Tape<T>,
    law: Tape<T>,
    observer: Tape<T>,
    b0: T,
    u_max: Option<T>,
}

impl<T: Lane> LaneGains<T> {
    /// The candidates' gains (`c.len() == T::LANES`), or `None` if their blocks differ.
    fn gather(c: &[Controller]) -> Option<Self> {
        debug_assert_eq!(c.len(), T::LANES);
        let z = T::splat(0.0);
        let lane = |f: &dyn Fn(&Controller) -> f64| {
            let mut v = [0.0; MAX_LANES];
            for (v, ctl) in v.iter_mut().zip(c) {
                *v = f(ctl);
            }
            T::load(&v)
        };
        let limited = c[0].u_max.is_some();
        if c.iter().any(|x| x.u_max.is_some() != limited) {
            return None;
        }
        Some(LaneGains {
            ctl: c[0],
            tracking: Tape::record(c, |ctl, k| {
                ctl.tracking.deriv_of(k, &[z, z], z);
            })?,
            reference: Tape::record(c, |ctl, k| {
                ctl.tracking.reference_of(k, &[z, z], z);
            })?,
            law: Tape::record(c, |ctl, k| {
                ctl.law.u0_of(k, z, z, z);
            })?,
            observer: Tape::record(c, |ctl, k| {
                ctl.observer.deriv_of(k, &[z, z, z], z, z, z);
            })?,
            b0: lane(&|x| x.b0),
            u_max: limited.then(|| lane(&|x| x.u_max.unwrap_or(0.0))),
        })
    }
}

impl<T: Lane> Gains<T> for LaneGains<T> {
    #[inline(always)]
    fn controller(&self) -> &Controller {
        &self.ctl
    }
    #[inline(always)]
    fn tracking(&self) -> impl Fn(&'static str, f64) -> T {
        self.tracking.reader()
    }
    #[inline(always)]
    fn reference(&self) -> impl Fn(&'static str, f64) -> T {
        self.reference.reader()
    }
    #[inline(always)]
    fn law(&self) -> impl Fn(&'static str, f64) -> T {
        self.law.reader()
    }
    #[inline(always)]
    fn observer(&self) -> impl Fn(&'static str, f64) -> T {
        self.observer.reader()
    }
    #[inline(always)]
    fn b0(&self) -> T {
        self.b0
    }
    #[inline(always)]
    fn u_max(&self) -> Option<T> {
        self.u_max
    }
}

/// The loop `l` with each controller of `controllers` in place of its own, `steps` steps
/// of `h` from rest, each into an empty accumulator with `acc`'s settings (samples already
/// in `acc` are not carried): result `i` is
/// `controllers[i]`'s figures or its own divergence, what [`ClosedLoop::figures`] gives
/// for it, bit for bit.
///
/// Candidates of the same block kinds (and actuator limit or none) go in pieces through the
/// widest kernel `simd` has (AVX-512: 16 lanes, AVX2: 8), a remainder through the narrowest
/// that holds it, padded with copies of its last candidate (lanes are independent);
/// candidates of other kinds than the first's, or every candidate on a CPU without the
/// lanes, one by one through the scalar path. `widest` caps the lanes of a piece (for
/// testing every kernel; below the narrowest kernel's width, the narrowest is used).
pub fn control_batch<P: WithPlant>(
    l: &ClosedLoop<P>,
    controllers: &[Controller],
    h: f64,
    steps: usize,
    acc: &ControlAccumulator,
    simd: Simd,
    widest: usize,
) -> Vec<Result<ControlMetrics, SimError>> {
    l.plant.with(Batch {
        l,
        controllers,
        h,
        steps,
        acc,
        simd,
        widest,
    })
}

/// [`control_batch`]'s arguments, waiting for the concrete plant.
struct Batch<'a, P> {
    l: &'a ClosedLoop<P>,
    controllers: &'a [Controller],
    h: f64,
    steps: usize,
    acc: &'a ControlAccumulator,
    simd: Simd,
    widest: usize,
}

/// The widths of the kernels on `simd`, narrowest first (each width is another
/// compiled copy of the loop: four, and the scalar path). The widest run two vectors
/// side by side (16 lanes on AVX-512, 8 on AVX2): the loop's chains of dependent
/// operations (the double-double logarithm of every power) leave the vector units idle
/// half the time on one vector, and a second independent one fills them.
fn widths(simd: Simd) -> &'static [usize] {
    match simd.resolve() {
        Simd::Avx512 => &[4, 8, 16],
        Simd::Avx2 => &[4, 8],
        _ => &[1],
    }
}

impl<P> OnPlant for Batch<'_, P> {
    type Out = Vec<Result<ControlMetrics, SimError>>;

    fn on<Q: Plant>(self, plant: &Q) -> Self::Out {
        let on = On::new(self.l, plant);
        let scalar = |c: &Controller| {
            let mut a = self.acc.lanes::<f64>();
            on.run(c, self.h, self.steps, &mut a).map(|()| a.finish())
        };
        let cs = self.controllers;
        let mut out: Vec<Option<Result<ControlMetrics, SimError>>> = vec![None; cs.len()];
        // the candidates that may share a batch with the first: same kinds, same limit
        let key = |c: &Controller| {
            (
                c.tracking.kind(),
                c.law.kind(),
                c.observer.kind(),
                c.u_max.is_some(),
            )
        };
        let (together, alone): (Vec<usize>, Vec<usize>) = match cs.first() {
            Some(first) => (0..cs.len()).partition(|&i| key(&cs[i]) == key(first)),
            None => (vec![], vec![]),
        };
        for i in alone {
            out[i] = Some(scalar(&cs[i]));
        }
        let ws = widths(self.simd);
        let widest = ws
            .iter()
            .copied()
            .filter(|&n| n <= self.widest)
            .max()
            .unwrap_or(ws[0]);
        for piece in together.chunks(widest) {
            let width = ws
                .iter()
                .copied()
                .find(|&n| n >= piece.len())
                .unwrap_or(widest);
            let lanes: Vec<Controller> = (0..width)
                .map(|j| cs[piece[j.min(piece.len() - 1)]])
                .collect();
            let r = kernels(self.simd, on, &lanes, self.h, self.steps, self.acc);
            match r {
                Some(r) => {
                    for (&i, m) in piece.iter().zip(r) {
                        out[i] = m;
                    }
                }
                None => {
                    for &i in piece {
                        out[i] = Some(scalar(&cs[i]));
                    }
                }
            }
        }
        out.into_iter()
            .map(|m| m.expect("every candidate is evaluated"))
            .collect()
    }
}

/// One kernel call's results: the first `lanes.len()` are the lanes', the rest `None`.
type Lanes = [Option<Result<ControlMetrics, SimError>>; WIDEST];

/// The kernel of `lanes.len()` lanes on `simd` (`None`: none runs here, or their blocks
/// read different constants).
#[cfg(target_arch = "x86_64")]
fn kernels<P, Q: Plant>(
    simd: Simd,
    on: On<'_, P, Q>,
    lanes: &[Controller],
    h: f64,
    steps: usize,
    acc: &ControlAccumulator,
) -> Option<Lanes> {
    use crate::lanes::x86::{avx2, avx512, Pair, F4, F8};
    // each kernel compiled with its lanes' features (a CPU without them, which
    // `Simd::resolve` has ruled out, would get the scalar path)
    match (simd.resolve(), lanes.len()) {
        (Simd::Avx512 | Simd::Avx2, 4) => avx2(call::<F4, P, Q>(on, lanes, h, steps, acc)).ok()?,
        (Simd::Avx2, 8) => avx2(call::<Pair<F4, F4>, P, Q>(on, lanes, h, steps, acc)).ok()?,
        (Simd::Avx512, 8) => avx512(call::<F8, P, Q>(on, lanes, h, steps, acc)).ok()?,
        (Simd::Avx512, 16) => avx512(call::<Pair<F8, F8>, P, Q>(on, lanes, h, steps, acc)).ok()?,
        _ => None,
    }
}

/// No kernel runs off x86-64: every candidate goes through the scalar path.
#[cfg(not(target_arch = "x86_64"))]
fn kernels<P, Q: Plant>(
    _: Simd,
    _: On<'_, P, Q>,
    _: &[Controller],
    _: f64,
    _: usize,
    _: &ControlAccumulator,
) -> Option<Lanes> {
    None
}

/// The kernel on lanes `T` as a closure, for [`crate::lanes::x86`]'s feature switches to
/// compile it with their features.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn call<'a, T: Lane, P, Q: Plant>(
    on: On<'a, P, Q>,
    c: &'a [Controller],
    h: f64,
    steps: usize,
    acc: &'a ControlAccumulator,
) -> impl FnOnce() -> Option<Lanes> + 'a {
    #[inline(always)]
    move || kernel::<T, P, Q>(on, c, h, steps, acc)
}

/// `T::LANES` candidates `c` in lockstep: lane `i` computes what the scalar loop computes
/// for `c[i]`.
#[inline(always)]
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
fn kernel<T: Lane, P, Q: Plant>(
    on: On<'_, P, Q>,
    c: &[Controller],
    h: f64,
    steps: usize,
    acc: &ControlAccumulator,
) -> Option<Lanes> {
    let g = LaneGains::<T>::gather(c)?;
    let mut a = acc.lanes::<T>();
    let at = on.lanes(&g, h, steps, &mut a);
    let mut when = [0.0; MAX_LANES];
    at.store(&mut when);
    let mut out: Lanes = std::array::from_fn(|_| None);
    a.finish_lanes(|i, m| out[i] = Some(outcome(when[i], m)));
    Some(out)
}
