//! The plain-text tables of the commands, laid out by comfy-table without borders: each
//! column aligned left or right, with its gap to the column before it and, where a table
//! keeps a column's width whatever its figures, a least width. Lines carry no trailing
//! spaces. (The Markdown tables are written as they are, by their commands.)

use comfy_table::presets::NOTHING;
use comfy_table::{CellAlignment, ColumnConstraint, Table, Width};

/// How one column is laid out.
#[derive(Clone, Copy, Debug)]
pub(super) struct Col {
    gap: u16,
    right: bool,
    least: u16,
}

/// A left-aligned column `gap` spaces after the one before it (or the line's start).
pub(super) const fn left(gap: u16) -> Col {
    Col {
        gap,
        right: false,
        least: 0,
    }
}

/// A right-aligned column `gap` spaces after the one before it (or the line's start).
pub(super) const fn right(gap: u16) -> Col {
    Col {
        gap,
        right: true,
        least: 0,
    }
}

impl Col {
    /// The column is at least `width` characters wide.
    pub(super) const fn at_least(self, width: u16) -> Col {
        Col {
            least: width,
            ..self
        }
    }
}

/// The lines of the table of `rows` (a header, if any, is the first row) under `cols`.
pub(super) fn lines(cols: &[Col], rows: &[Vec<String>]) -> Vec<String> {
    let mut t = Table::new();
    t.load_style(NOTHING);
    for r in rows {
        t.add_row(r.clone());
    }
    for (c, col) in t.column_iter_mut().enumerate() {
        let Some(spec) = cols.get(c) else { continue };
        col.set_padding((spec.gap, 0));
        col.set_cell_alignment(if spec.right {
            CellAlignment::Right
        } else {
            CellAlignment::Left
        });
        if spec.least > 0 {
            let width = Width::Fixed(spec.least + spec.gap);
            col.set_constraint(ColumnConstraint::LowerBoundary(width));
        }
    }
    t.lines().map(|l| l.trim_end().to_string()).collect()
}

/// The table as text, a line each.
pub(super) fn render(cols: &[Col], rows: &[Vec<String>]) -> String {
    lines(cols, rows).into_iter().map(|l| l + "\n").collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(cells: &[&str]) -> Vec<String> {
        cells.iter().map(|c| c.to_string()).collect()
    }

    /// Alignment, gaps, least widths and the widest cell decide the layout; no line ends
    /// in spaces.
    #[test]
    fn columns_take_their_alignment_gap_and_least_width() {
        let cols = [left(2).at_least(6), right(1).at_least(5), left(3)];
        let text = render(
            &cols,
            &[
                row(&["name", "value", ""]),
                row(&["a", "1.5", "note"]),
                row(&["longer_name", "-22", ""]),
            ],
        );
        assert_eq!(
            text,
            "  name        value\n  a             1.5   note\n  longer_name   -22\n"
        );
    }
}
