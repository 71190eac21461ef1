//! The plain-text table of `sond compare`: every row beside the paper's figures, the
//! approximation footnotes, and each row's step-halving report.

use std::path::Path;

use sim::stepping::{Mode, StepChoice};
use sim::Scenario;

use super::compare::{indices, Row};
use super::text_table::{self, left, right};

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
        // The figures beside the paper's: ten characters a column, a pair of columns an
        // index; a row that failed says why after its method.
        let figure = right(1).at_least(10);
        let mut cols = vec![left(2).at_least(10)];
        for i in 0..4 {
            cols.extend([right(if i == 0 { 1 } else { 2 }).at_least(10), figure]);
        }
        cols.push(left(2));
        let mut grid = vec![[
            "method",
            "MSE",
            "(paper)",
            "IAE",
            "(paper)",
            "ITAE",
            "(paper)",
            "ITSE",
            "(paper)",
            "converged?",
        ]
        .map(String::from)
        .to_vec()];
        for r in mine.iter().filter(|r| r.refinement.is_some()) {
            let Some(rf) = &r.refinement else { continue };
            let paper = r.paper.map(|p| [p.mse, p.iae, p.itae, p.itse]);
            let mut line = vec![r.method.clone()];
            for (i, v) in indices(&rf.levels[0].figures).iter().enumerate() {
                line.push(format!("{v:.6}"));
                line.push(paper.map_or("–".to_string(), |p| format!("{:.6}", p[i])));
            }
            line.push(
                if r.converged == Some(true) {
                    "yes"
                } else {
                    "NO"
                }
                .into(),
            );
            grid.push(line);
        }
        let mut lines = text_table::lines(&cols, &grid).into_iter();
        let width = grid
            .iter()
            .map(|l| l[0].chars().count())
            .max()
            .unwrap_or(0)
            .max(10);
        let _ = writeln!(out, "\n{}", lines.next().unwrap_or_default());
        for r in &mine {
            match (&r.refinement, &r.error) {
                (Some(_), _) => {
                    let _ = writeln!(out, "{}", lines.next().unwrap_or_default());
                }
                (None, Some(e)) => {
                    let _ = writeln!(out, "  {:<width$} FAILED: {e}", r.method);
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
            let mut grid = vec![[
                "h [s]",
                "MSE",
                "IAE",
                "ITAE",
                "ITSE",
                "max Δ→h/2",
                "order",
                "noise seen",
                "",
            ]
            .map(String::from)
            .to_vec()];
            let m = &rf.max_change_per_halving;
            for (k, l) in rf.levels.iter().enumerate() {
                // Observed order of the largest change: log2(Δ_{k−1}/Δ_k).
                let order = match (k.checked_sub(1).and_then(|j| m.get(j)), m.get(k)) {
                    (Some(a), Some(b)) if *a > 0.0 && *b > 0.0 => format!("{:.2}", (a / b).log2()),
                    _ => "–".to_string(),
                };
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
                    "← converged"
                } else {
                    ""
                };
                let mut line = vec![format!("{}", l.step)];
                line.extend(indices(&l.figures).iter().map(|v| format!("{v:.6}")));
                line.extend([change, order, seen.into(), mark.into()]);
                grid.push(line);
            }
            let cols = [
                right(4).at_least(12),
                right(1).at_least(10),
                right(1).at_least(10),
                right(1).at_least(10),
                right(1).at_least(10),
                right(2).at_least(9),
                right(2).at_least(6),
                right(2).at_least(10),
                left(2),
            ];
            out.push_str(&text_table::render(&cols, &grid));
        }
        out.push('\n');
    }
    out
}
