//! Files we write are written atomically and durably: a temporary file beside the target,
//! flushed to the disk, renamed over it, and the directory flushed. Files we read as input
//! are read through one size limit.

use std::fs::File;
use std::io::{Read, Write};
use std::path::Path;

use anyhow::{bail, Context, Result};

/// The largest input file (config, record, checkpoint) read, in bytes: 16 MiB, some
/// thousand times the largest bundled config, refused before it is read whole.
pub const MAX_INPUT_BYTES: u64 = 16 << 20;

/// Write `bytes` to `path` atomically (a reader sees the old file or the new one, never
/// half) and durably (once this returns, the new file survives a power loss: its data is
/// synced before the rename, the rename by syncing the directory after it).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path, "tmp");
    let written = File::create(&tmp)
        .and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all()))
        .with_context(|| format!("cannot write {}", tmp.display()))
        .and_then(|()| {
            std::fs::rename(&tmp, path)
                .with_context(|| format!("cannot move {} over it", tmp.display()))
        });
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(e).with_context(|| format!("cannot write {}", path.display()));
    }
    sync_dir(path).with_context(|| format!("cannot write {}", path.display()))
}

/// Sync the directory that holds `path`, so that a rename into it is on the disk.
#[cfg(unix)]
fn sync_dir(path: &Path) -> Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    File::open(dir)
        .and_then(|d| d.sync_all())
        .with_context(|| format!("cannot sync the directory {}", dir.display()))
}

/// Elsewhere a directory cannot be opened to be synced; the rename is what there is.
#[cfg(not(unix))]
fn sync_dir(_: &Path) -> Result<()> {
    Ok(())
}

/// Read the input file `path` as text, refusing one over [`MAX_INPUT_BYTES`] by its size
/// before reading it, and reading no more than the limit (and one byte) of a file whose
/// size is not known ahead (a pipe) or grows meanwhile.
pub fn read_input(path: &Path) -> Result<String> {
    read_limited(path, MAX_INPUT_BYTES)
}

fn read_limited(path: &Path, limit: u64) -> Result<String> {
    let name = path.display();
    let over = |size: String| {
        format!(
            "{name}: the file is {size}, over the limit of {limit} bytes ({} MiB) for an input file",
            limit >> 20
        )
    };
    let file = File::open(path).with_context(|| format!("cannot read {name}"))?;
    let size = file
        .metadata()
        .with_context(|| format!("cannot read {name}"))?
        .len();
    if size > limit {
        bail!(over(format!("{size} bytes")));
    }
    let mut text = String::new();
    file.take(limit + 1)
        .read_to_string(&mut text)
        .with_context(|| format!("cannot read {name}"))?;
    if text.len() as u64 > limit {
        bail!(over("longer than that".into()));
    }
    Ok(text)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("a.json");
        write_atomic(&f, b"one").unwrap();
        write_atomic(&f, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&f).unwrap(), "two");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // a target that cannot be replaced (a directory) fails and leaves no temporary
        let sub = dir.path().join("sub.json");
        std::fs::create_dir(&sub).unwrap();
        std::fs::write(sub.join("x"), "x").unwrap();
        assert!(write_atomic(&sub, b"x").is_err());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn an_input_over_the_limit_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("big.json");
        std::fs::write(&f, "x".repeat(101)).unwrap();
        let e = format!("{:#}", read_limited(&f, 100).unwrap_err());
        assert!(e.contains("big.json") && e.contains("101 bytes"), "{e}");
        assert!(e.contains("limit of 100 bytes"), "{e}");
        assert_eq!(read_limited(&f, 101).unwrap().len(), 101);
    }
}
