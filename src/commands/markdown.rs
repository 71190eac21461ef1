//! `sond compare --markdown`: Tables II and III as Markdown, at the paper's step and
//! converged, beside the paper's figures (docs/results.md's section is this output).

use std::fmt::Write;
use std::path::Path;

use sim::refine::TrendKind;
use sim::Scenario;

use super::compare::{indices, Row};
use super::table;

/// Six decimals, as the paper prints them.
fn f6(v: f64) -> String {
    format!("{v:.6}")
}

/// The tables for every scenario, in the order given.
pub(super) fn render(scenarios: &[(&Path, Scenario)], rows: &[Row]) -> String {
    let mut out = String::new();
    for (path, s) in scenarios {
        let mine: Vec<&Row> = rows
            .iter()
            .filter(|r| r.config == path.display().to_string())
            .collect();
        let noise: Vec<String> = s.noise.iter().map(|n| n.describe()).collect();
        let _ = writeln!(
            out,
            "### {} (`{}`)\n\nr(t) = {}{}; {}, h = {} s, t = 0 … {} s.\n",
            s.name,
            path.display(),
            s.signal.describe(),
            if noise.is_empty() {
                String::new()
            } else {
                format!(" + {}", noise.join(" + "))
            },
            s.scheme.name().to_uppercase(),
            s.step,
            s.horizon(),
        );
        match table::stepping_text(s) {
            Some(text) => {
                let _ = writeln!(out, "{}. Ours | paper:\n", capitalise(&text));
            }
            None => {
                let _ = writeln!(
                    out,
                    "At the paper's step (h = {} s), ours | paper:\n",
                    s.step
                );
            }
        }
        let _ = writeln!(
            out,
            "| method | MSE | paper | IAE | paper | ITAE | paper | ITSE | paper |"
        );
        let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|");
        for r in &mine {
            let _ = write!(out, "| {} |", escape(&r.method));
            match &r.refinement {
                Some(rf) => {
                    let ours = indices(&rf.levels[0].figures);
                    let paper = r.paper.map(|p| [p.mse, p.iae, p.itae, p.itse]);
                    for (i, v) in ours.iter().enumerate() {
                        let p = paper.map_or("–".to_string(), |p| f6(p[i]));
                        let _ = write!(out, " {} | {} |", f6(*v), p);
                    }
                    out.push('\n');
                }
                None => {
                    let e = r.error.as_deref().unwrap_or("no figures");
                    let _ = writeln!(out, " failed: {} |||||||| ", escape(e));
                }
            }
        }
        if s.is_sampled() {
            let _ = writeln!(
                out,
                "\nSampled-data mode: the discrete algorithm at Ts is the system, so no step \
                 refinement applies; the figures above are the target's."
            );
        } else {
            converged_table(&mut out, s, &mine);
        }
        let mut notes = Vec::new();
        for r in mine.iter().filter(|r| r.approximation) {
            notes.push(format!(
                "- \\* {}: approximation — {}.",
                escape(&r.method),
                r.approximation_note.unwrap_or("")
            ));
        }
        if s.is_sampled() {
            for a in s.aliasing(s.step) {
                notes.push(format!(
                    "- Folded by the sampling (physical): {}.",
                    escape(&a.to_string())
                ));
            }
        } else if !s.aliasing(s.step).is_empty() {
            notes.push(
                "- The noise is not resolved by the base step (it is aliased): the figures at \
                 that step speak of the sampled input only, and the finest steps begin to \
                 resolve it."
                    .to_string(),
            );
        }
        if !notes.is_empty() {
            let _ = writeln!(out, "\n{}", notes.join("\n"));
        }
        out.push('\n');
    }
    out
}

/// Keep a cell from breaking the table.
fn escape(s: &str) -> String {
    s.replace('|', "\\|").replace('*', "\\*")
}

fn capitalise(s: &str) -> String {
    let mut c = s.chars();
    c.next().map_or(String::new(), |f| {
        f.to_uppercase().collect::<String>() + c.as_str()
    })
}

fn converged_table(out: &mut String, s: &Scenario, mine: &[&Row]) {
    let tol = mine
        .iter()
        .find_map(|r| r.refinement.as_ref().map(|rf| rf.tolerance))
        .unwrap_or(s.refinement.tolerance);
    let _ = writeln!(
        out,
        "\nConverged (the step halved until every index changes by at most {} % on a \
             further halving; up to {} halvings):\n",
        100.0 * tol,
        s.refinement.max_halvings
    );
    let _ = writeln!(
        out,
        "| method | h [s] | MSE | IAE | ITAE | ITSE | step halving |"
    );
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---|");
    for r in mine {
        let Some(rf) = &r.refinement else { continue };
        let (step, figs) = match (rf.converged_step, &rf.converged_figures) {
            (Some(h), Some(f)) => (format!("{h}"), indices(f)),
            _ => {
                let last = rf.levels.last().expect("a refinement has levels");
                (format!("{} (finest)", last.step), indices(&last.figures))
            }
        };
        let verdict = match rf.trend_kind {
            TrendKind::ConvergedAtBase => "converged at the paper's step".to_string(),
            TrendKind::ConvergedFiner => "converged; the paper's step is not".to_string(),
            TrendKind::ShrinkingNotYetConverged => {
                "not converged; changes still shrink with h".to_string()
            }
            TrendKind::NotShrinking => {
                "no classical convergence: changes do not shrink with h".to_string()
            }
            TrendKind::Undetermined => "undetermined".to_string(),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            escape(&r.method),
            step,
            f6(figs[0]),
            f6(figs[1]),
            f6(figs[2]),
            f6(figs[3]),
            verdict
        );
    }
}
