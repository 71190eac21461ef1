//! `sond export`: a tuned record in another tool's format (see the `export` crate).

use std::process::ExitCode;

use anyhow::Result;
use tune::TunedRecord;

use crate::cli::ExportArgs;
use app::fsutil::write_atomic;
use export::Export;

/// Run `sond export`.
pub fn run(args: &ExportArgs) -> Result<ExitCode> {
    let record: TunedRecord = super::eval::load_record(&args.record)?;
    super::validate::admit_record(&args.record.display().to_string(), &record, args.ts)?;
    let set = Export::from_record(&record, args.ts, args.scheme)
        .map_err(|e| anyhow::anyhow!("{}: {e}", args.record.display()))?;
    let text = set.render(args.format);
    match &args.out {
        Some(path) => {
            write_atomic(path, text.as_bytes())?;
            eprintln!("wrote {}", path.display());
        }
        None => print!("{text}"),
    }
    Ok(ExitCode::SUCCESS)
}
