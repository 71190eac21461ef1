//! The plain-text table of `sond compare`: every row beside the paper's figures, the
//! approximation footnotes, and each row's step-halving report.

use std::path::Path;

use sim::stepping::{Mode, StepChoice};
use sim::Scenario;

use super::compare::{indices, Row};

/// How the step was chosen, when it was not given as a number: the `auto` rule's
/// deciding bound, or the sampled-data mode's period, phase and semantics.
pub(super) fn stepping_text(s: &Scenario) -> Option<String> {
    match (&s.mode, &s.step_choice) {
        (Mode::Sampled { ts, phase }, _) => Some(format!(
            "sampled-data mode: Ts = {ts} s, first sample at t0 = {phase:.9} s; each sample \
             r_k = r(t0 + k·Ts) is held over its period and the ODE methods take one {} step \
             per sample (Han TD its own update); indices at t0 + k·Ts",
            s.scheme.name()
        )),
        (_, StepChoice::Auto { reason }) => Some(format!(
            "step \"auto\": h = {} s, decided by {reason}",
            s.step
        )),
        _ => None,
    }
}

/// The table for every scenario, in the order given.
pub(super) fn render(scenarios: &[(&Path, Scenario)], rows: &[Row]) -> String {
    use std::fmt::Write;
    let mut out = String::new();
    for (path, s) in scenarios {
        let noise = if s.noise.is_empty() {
            String::new()
        } else {
            let n: Vec<String> = s.noise.iter().map(|n| n.describe()).collect();
            format!(" + noise {}", n.join(" + "))
        };
        let _ = writeln!(
            out,
            "{} ({}): r(t) = {}{}\n  {}, h = {} s, {} steps; indices on t ∈ [{}, {}) s",
            s.name,
            path.display(),
            s.signal.describe(),
            noise,
            s.scheme.name(),
            s.step,
            s.steps,
            s.window.start,
            s.window.end,
        );
        if let Some(text) = stepping_text(s) {
            let _ = writeln!(out, "  {text}");
        }
        let mine: Vec<&Row> = rows
            .iter()
            .filter(|r| r.config == path.display().to_string())
            .collect();
        for w in mine.first().map_or(&[][..], |r| &r.warnings[..]) {
            if s.is_sampled() {
                let _ = writeln!(out, "  FOLDED (sampled-data, physical): {w}");
            } else {
                let _ = writeln!(out, "  WARNING (allow_aliasing): {w}");
            }
        }
        let _ = writeln!(
            out,
            "\n  {:<10} {:>10} {:>10}  {:>10} {:>10}  {:>10} {:>10}  {:>10} {:>10}  converged?",
            "method", "MSE", "(paper)", "IAE", "(paper)", "ITAE", "(paper)", "ITSE", "(paper)"
        );
        for r in &mine {
            let _ = write!(out, "  {:<10}", r.method);
            match (&r.refinement, &r.error) {
                (Some(rf), _) => {
                    let ours = indices(&rf.levels[0].figures);
                    let paper = r.paper.map(|p| [p.mse, p.iae, p.itae, p.itse]);
                    for (i, v) in ours.iter().enumerate() {
                        let p = paper.map_or("–".to_string(), |p| format!("{:.6}", p[i]));
                        let _ = write!(out, " {v:>10.6} {p:>10} ");
                    }
                    let _ = writeln!(
                        out,
                        " {}",
                        if r.converged == Some(true) {
                            "yes"
                        } else {
                            "NO"
                        }
                    );
                }
                (None, Some(e)) => {
                    let _ = writeln!(out, " FAILED: {e}");
                }
                (None, None) => unreachable!("a row has figures or an error"),
            }
        }
        if !s.signal.has_derivative() {
            let _ = writeln!(
                out,
                "  the measured signal has no reference derivative: the error indices are \
                 undefined (NaN); the ground-truth-free ones (docs/configs.md):"
            );
            for r in &mine {
                if let (Some(f), Some(tv)) = (r.fidelity, r.total_variation) {
                    let _ = writeln!(
                        out,
                        "    {:<10} fidelity {f:.6e}, total variation per sample {tv:.6e}",
                        r.method
                    );
                }
            }
        }
        for r in mine.iter().filter(|r| r.approximation) {
            let _ = writeln!(
                out,
                "  * {}: APPROXIMATION — {}",
                r.method,
                r.approximation_note.unwrap_or("")
            );
        }
        for r in &mine {
            let Some(rf) = &r.refinement else { continue };
            let _ = writeln!(
                out,
                "\n  {} step halving (tolerance {} %): {}",
                r.method,
                100.0 * rf.tolerance,
                rf.verdict
            );
            let _ = writeln!(
                out,
                "    {:>12} {:>10} {:>10} {:>10} {:>10}  {:>9}  {:>6}  {:>10}",
                "h [s]", "MSE", "IAE", "ITAE", "ITSE", "max Δ→h/2", "order", "noise seen"
            );
            let m = &rf.max_change_per_halving;
            for (k, l) in rf.levels.iter().enumerate() {
                // Observed order of the largest change: log2(Δ_{k−1}/Δ_k).
                let order = match (k.checked_sub(1).and_then(|j| m.get(j)), m.get(k)) {
                    (Some(a), Some(b)) if *a > 0.0 && *b > 0.0 => format!("{:.2}", (a / b).log2()),
                    _ => "–".to_string(),
                };
                let f = indices(&l.figures);
                let change = l
                    .change_to_finer
                    .as_ref()
                    .map(|c| c.values().copied().fold(0.0, f64::max))
                    .map_or("–".to_string(), |v| format!("{:.3} %", 100.0 * v));
                let seen = if l.aliased_noise.is_empty() {
                    "resolved"
                } else {
                    "ALIASED"
                };
                let mark = if Some(l.step) == rf.converged_step {
                    "  ← converged"
                } else {
                    ""
                };
                let _ = writeln!(
                    out,
                    "    {:>12} {:>10.6} {:>10.6} {:>10.6} {:>10.6}  {:>9}  {:>6}  {:>10}{mark}",
                    format!("{}", l.step),
                    f[0],
                    f[1],
                    f[2],
                    f[3],
                    change,
                    order,
                    seen
                );
            }
        }
        out.push('\n');
    }
    out
}
