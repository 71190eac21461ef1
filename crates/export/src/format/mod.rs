//! The formats of `sond export`, one file each, and their registry ([`formats!`]): a
//! format is a value that renders each kind of set ([`Exporter`]); [`Format`] (its
//! names, titles and the command line's accepted values) follows from the registry.
//!
//! The shape is hyperfine's exporters (`src/export/`): one trait every format
//! implements, one file per format, and for the formats that are alike (there: the
//! markup tables; here: the code dialects) a second trait, [`dialect::Dialect`], holding
//! what differs between them, with the printing logic written once over it.
//!
//! A new format: its file here, implementing [`Exporter`] (a programming language:
//! [`dialect::Dialect`] too, so that the shared printers write its statements, blocks
//! and helpers), and one line in [`formats!`] below.

use crate::controller::ControllerSet;
use crate::filter::FilterSet;
use crate::ExportSet;

pub(crate) mod dialect;

/// One export format: its name on the command line, what it holds in words, and the
/// text of each kind of tuned set in it.
pub(crate) trait Exporter: Sync {
    /// Name on the command line (`--format json`).
    fn name(&self) -> &'static str;
    /// What the format holds, in words (the command line's help; no final period, which
    /// clap drops).
    fn title(&self) -> &'static str;
    /// A differentiator's parameters and its sampled update.
    fn differentiator(&self, set: &ExportSet) -> String;
    /// A controller's parameters and its sampled control step.
    fn controller(&self, set: &ControllerSet) -> String;
    /// A discrete-time filter's design and its update.
    fn filter(&self, set: &FilterSet) -> String;
}

/// An output format of `sond export`: one of [`Format::ALL`], the registry's formats.
#[derive(Clone, Copy)]
pub struct Format(&'static dyn Exporter);

/// The registry: each format's module (a file in this directory) and its exporter, in
/// the order `sond export --help` lists them. Declares the modules too, so that a new
/// format is its file plus one line here.
macro_rules! formats {
    ($( $module:ident :: $exporter:ident ),+ $(,)?) => {
        $( mod $module; )+

        impl Format {
            /// Every format, in the order `sond export --help` lists them.
            pub const ALL: &'static [Format] = &[$( Format(&$module::$exporter) ),+];
        }
    };
}

formats! {
    json::Json,
    matlab::Matlab,
    python::Python,
    c::C,
    csv::Csv,
}

impl Format {
    /// Name on the command line (`--format json`).
    pub fn name(self) -> &'static str {
        self.0.name()
    }

    /// What the format holds, in words (the command line's help).
    pub fn title(self) -> &'static str {
        self.0.title()
    }

    /// The format by its name on the command line.
    pub fn from_name(name: &str) -> Option<Format> {
        Format::ALL.iter().copied().find(|f| f.name() == name)
    }

    pub(crate) fn exporter(self) -> &'static dyn Exporter {
        self.0
    }
}

impl PartialEq for Format {
    fn eq(&self, other: &Self) -> bool {
        self.name() == other.name()
    }
}

impl Eq for Format {}

impl std::fmt::Debug for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Format({:?})", self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_format_is_found_by_its_name_and_no_other() {
        let names: Vec<&str> = Format::ALL.iter().map(|f| f.name()).collect();
        for n in ["json", "matlab", "python", "c", "csv"] {
            assert_eq!(
                names.iter().filter(|m| **m == n).count(),
                1,
                "{n} in {names:?}"
            );
        }
        for f in Format::ALL.iter().copied() {
            assert_eq!(Format::from_name(f.name()), Some(f));
            assert!(!f.title().ends_with('.'), "clap's help drops the period");
        }
        assert_eq!(Format::from_name("JSON"), None);
        assert_eq!(Format::from_name(""), None);
    }
}
