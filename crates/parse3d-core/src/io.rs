//! Atomic file and folder output.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::CoreError;

/// Writes `bytes` to `path` atomically: the bytes go to a temporary file in
/// the same folder, which is then renamed over `path`. A reader never sees a
/// half-written file, and a failed write leaves any old file untouched.
///
/// # Errors
/// [`CoreError::Io`] naming `path` when its folder is missing or not writable,
/// or the disk is full; [`CoreError::InvalidParameter`] for a path without a
/// file name (such as `/` or `..`).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Like [`write_atomic`], but the content is produced by `fill` writing into
/// a buffered writer.
///
/// # Errors
/// Those of [`write_atomic`], and [`CoreError::Io`] with the error `fill`
/// returned.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), CoreError> {
    let (dir, name) = parent_and_name(path)?;
    let tmp = dir.join(format!(".{name}.{}.tmp", unique_suffix()));
    let result = (|| -> std::io::Result<()> {
        let file = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(CoreError::io(path, e));
    }
    Ok(())
}

/// Writes a whole folder atomically: `fill` writes into a fresh temporary sibling of `dir`
/// (`.<name>.partial-<suffix>`), which is then renamed to `dir`, replacing any folder already there. A reader, or a
/// rerun after the process was killed, sees the old folder, the complete new one, or none, never a half-written
/// one; leftovers of killed writes are hidden siblings that [`remove_partial_dirs`] clears.
///
/// # Errors
/// [`CoreError::Io`] naming `dir` when its parent is missing or not writable, or when the temporary folder cannot
/// be renamed; [`CoreError::InvalidParameter`] for a path without a file name; any error `fill` returns (the
/// temporary folder is then removed and `dir` left as it was).
pub fn write_dir_atomic<E: From<CoreError>>(dir: &Path, fill: impl FnOnce(&Path) -> Result<(), E>) -> Result<(), E> {
    let (parent, name) = parent_and_name(dir)?;
    let tmp = parent.join(format!(".{name}.partial-{}", unique_suffix()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir(&tmp).map_err(|e| CoreError::io(dir, e))?;
    if let Err(e) = fill(&tmp) {
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(e);
    }
    // A folder cannot be renamed over a non-empty one: the old one steps aside first.
    let old = parent.join(format!(".{name}.old-{}", unique_suffix()));
    let had_old = std::fs::rename(dir, &old).is_ok();
    if let Err(e) = std::fs::rename(&tmp, dir) {
        if had_old {
            let _ = std::fs::rename(&old, dir);
        }
        let _ = std::fs::remove_dir_all(&tmp);
        return Err(CoreError::io(dir, e).into());
    }
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

/// Removes the leftovers of [`write_dir_atomic`] calls that were killed in `parent`: hidden `.<name>.partial-*` and
/// `.<name>.old-*` folders. Returns how many were removed; an unreadable `parent` removes none.
pub fn remove_partial_dirs(parent: &Path) -> usize {
    let Ok(entries) = std::fs::read_dir(parent) else { return 0 };
    entries
        .filter_map(Result::ok)
        .filter(|e| {
            let n = e.file_name();
            let n = n.to_string_lossy();
            n.starts_with('.') && (n.contains(".partial-") || n.contains(".old-")) && e.path().is_dir()
        })
        .filter(|e| std::fs::remove_dir_all(e.path()).is_ok())
        .count()
}

/// The parent folder (`.` for a bare name) and the file name of `path`.
fn parent_and_name(path: &Path) -> Result<(std::path::PathBuf, String), CoreError> {
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| CoreError::invalid("output path", format!("{} has no file name", path.display())))?;
    Ok((parent, name.to_string_lossy().into_owned()))
}

/// A suffix no other write of this or any other live process uses at the same
/// time: the process id and a process-wide counter, so that threads writing the
/// same path each have a temporary file of their own.
fn unique_suffix() -> String {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    format!("{}-{}", std::process::id(), NEXT.fetch_add(1, Ordering::Relaxed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threads_writing_one_path_never_share_a_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("shared.bin");
        std::thread::scope(|s| {
            for t in 0..8u8 {
                let p = &p;
                s.spawn(move || {
                    for _ in 0..50 {
                        write_atomic(p, &[t; 4096]).unwrap();
                    }
                });
            }
        });
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(bytes.len(), 4096);
        assert!(bytes.iter().all(|&b| b == bytes[0]), "the file is one writer's whole content");
        let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1, "no temporary file is left behind");
    }

    #[test]
    fn writes_and_replaces() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(leftovers.len(), 1);
    }

    #[test]
    fn unwritable_folder_is_an_io_error() {
        let err = write_atomic(Path::new("/nonexistent-dir-parse3d/x.txt"), b"x").unwrap_err();
        assert!(matches!(err, CoreError::Io { .. }), "{err}");
    }

    #[test]
    fn a_folder_written_atomically_replaces_the_old_one_whole_or_not_at_all() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("out");
        write_dir_atomic::<CoreError>(&dir, |d| write_atomic(&d.join("a.txt"), b"first")).unwrap();
        write_dir_atomic::<CoreError>(&dir, |d| write_atomic(&d.join("b.txt"), b"second")).unwrap();
        assert!(!dir.join("a.txt").exists(), "the old folder is replaced, not merged");
        assert_eq!(std::fs::read(dir.join("b.txt")).unwrap(), b"second");
        // A failing fill leaves the previous folder as it was and no temporary folder behind.
        let failed = write_dir_atomic(&dir, |d| {
            write_atomic(&d.join("c.txt"), b"half")?;
            Err(CoreError::invalid("fill", "stopped"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(dir.join("b.txt")).unwrap(), b"second");
        let names: Vec<String> =
            std::fs::read_dir(root.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
        assert_eq!(names, ["out"]);
    }

    #[test]
    fn leftovers_of_killed_folder_writes_are_removed() {
        let root = tempfile::tempdir().unwrap();
        for name in [".x.partial-1-2", ".y.old-3-4", "kept", ".hidden"] {
            std::fs::create_dir(root.path().join(name)).unwrap();
        }
        assert_eq!(remove_partial_dirs(root.path()), 2);
        assert!(root.path().join("kept").exists() && root.path().join(".hidden").exists());
    }
}
