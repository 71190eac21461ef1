//! `sond schema`: list the JSON Schemas, or write them (as checked in under docs/schema/).

use std::process::ExitCode;

use anyhow::Result;

use crate::cli::SchemaArgs;
use app::fsutil::{ensure_dir, write_atomic};
use app::schema::{describe, file_name, text, KINDS};

/// Run `sond schema`.
pub fn run(args: &SchemaArgs) -> Result<ExitCode> {
    match &args.write {
        Some(dir) => {
            ensure_dir(dir)?;
            for kind in KINDS {
                let path = dir.join(file_name(kind));
                write_atomic(&path, text(kind).expect("a known kind").as_bytes())?;
                eprintln!("wrote {}", path.display());
            }
        }
        None => {
            for kind in KINDS {
                println!("{}  {}", file_name(kind), describe(kind));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
