//! Files we write are written atomically: a temporary file beside the target, then a rename.

use std::path::Path;

use anyhow::{Context, Result};

/// Write `bytes` to `path` atomically (a reader sees the old file or the new one, never half).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path, "tmp");
    std::fs::write(&tmp, bytes).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("cannot move {} to {}", tmp.display(), path.display()))
}

/// A temporary name beside `path` that keeps its extension (some encoders go by it):
/// `dir/name.<tag>-<pid>.ext`.
pub fn temp_path(path: &Path, tag: &str) -> std::path::PathBuf {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("out");
    let name = match path.extension().and_then(|e| e.to_str()) {
        Some(ext) => format!(".{stem}.{tag}-{}.{ext}", std::process::id()),
        None => format!(".{stem}.{tag}-{}", std::process::id()),
    };
    path.with_file_name(name)
}

/// Create `dir` and its parents if missing.
pub fn ensure_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create directory {}", dir.display()))
}
