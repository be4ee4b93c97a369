//! Reading input files with a bound, and the product's output files (native only): each is written whole or not at all, never over one of the run's
//! inputs, never through a symbolic link and never onto a device or a directory.
//!
//! A file is written to a temporary file in the same directory, synced, then renamed over the
//! destination (`tempfile` does the temporary file; a rename within one directory is atomic on
//! the platforms this crate runs on), so a reader sees the old file or the new one. Output paths
//! are checked with [`check_output`] before a run starts, so a long run does not fail at its end.

#[cfg(not(target_arch = "wasm32"))]
use std::io::Write;
use std::path::{Path, PathBuf};

/// Checks that `path` may be written as an output: its directory exists, it is not a symbolic
/// link, a device or a directory, and it is not the same file as any of `inputs`.
pub fn check_output(path: &Path, inputs: &[&Path]) -> Result<(), String> {
    let shown = path.display();
    if path.as_os_str().is_empty() {
        return Err("the output path is empty".into());
    }
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        if meta.file_type().is_symlink() {
            return Err(format!("{shown}: is a symbolic link; heatplan does not write through links (give the path it points to)"));
        }
        if meta.is_dir() {
            return Err(format!("{shown}: is a directory, not a file"));
        }
        if !meta.is_file() {
            return Err(format!("{shown}: is not a regular file (a device or a pipe); heatplan writes only regular files"));
        }
        for input in inputs {
            if same_file(path, input) {
                return Err(format!("{shown}: is also an input of this run; write the output to another path"));
            }
        }
    }
    let dir = parent_dir(path);
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(format!("{shown}: {} is not a directory", dir.display())),
        Err(e) => Err(format!("{shown}: its directory {} cannot be used: {e}", dir.display())),
    }
}

/// The first `cap + 1` bytes of the file at `path` at most: a caller that finds more than `cap`
/// refuses the file as too large, and a device that never ends (`/dev/zero`) is not read on.
pub fn read_at_most(path: &Path, cap: u64) -> std::io::Result<Vec<u8>> {
    use std::io::Read as _;
    let mut bytes = Vec::new();
    std::fs::File::open(path)?.take(cap + 1).read_to_end(&mut bytes)?;
    Ok(bytes)
}

/// Writes `bytes` to `path` whole or not at all (see the module doc).
#[cfg(not(target_arch = "wasm32"))]
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes the output of `write` to `path` whole or not at all: if `write` fails (a full disk, a
/// file-size limit, an error of the caller's), the destination keeps what it held and no
/// temporary file is left behind.
#[cfg(not(target_arch = "wasm32"))]
pub fn write_atomic_with(path: &Path, write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>) -> Result<(), String> {
    check_output(path, &[])?;
    let shown = path.display();
    let dir = parent_dir(path);
    let mut tmp = tempfile::Builder::new()
        .prefix(".heatplan-")
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(|e| format!("{shown}: cannot create a temporary file in {}: {e}", dir.display()))?;
    {
        let mut out = std::io::BufWriter::new(tmp.as_file_mut());
        write(&mut out).map_err(|e| format!("{shown}: cannot write: {e}"))?;
        out.flush().map_err(|e| format!("{shown}: cannot write: {e}"))?;
    }
    tmp.as_file().sync_all().map_err(|e| format!("{shown}: cannot sync: {e}"))?;
    tmp.persist(path).map_err(|e| format!("{shown}: cannot replace: {}", e.error))?;
    // The rename is durable once the directory is synced (not possible on every platform).
    if let Ok(d) = std::fs::File::open(&dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

/// The directory a path's file lives in (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Whether two paths name the same existing file (following links).
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

#[cfg(all(test, not(target_arch = "wasm32")))]
mod tests {
    use super::*;

    fn dir() -> tempfile::TempDir {
        tempfile::tempdir().unwrap()
    }

    fn entries(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn writes_a_new_file_and_replaces_an_old_one() {
        let d = dir();
        let p = d.path().join("out.json");
        write_atomic(&p, b"first").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"first");
        write_atomic(&p, b"second").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"second");
        assert_eq!(entries(d.path()), vec!["out.json"]);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary() {
        let d = dir();
        let p = d.path().join("out.json");
        std::fs::write(&p, b"good").unwrap();
        let err = write_atomic_with(&p, |w| {
            w.write_all(b"half of a new fi")?;
            Err(std::io::Error::other("disk full"))
        })
        .unwrap_err();
        assert!(err.contains("disk full"), "{err}");
        assert_eq!(std::fs::read(&p).unwrap(), b"good");
        assert_eq!(entries(d.path()), vec!["out.json"]);
    }

    #[cfg(unix)]
    #[test]
    fn refuses_links_devices_directories_and_inputs() {
        let d = dir();
        let target = d.path().join("target.txt");
        std::fs::write(&target, b"keep").unwrap();
        let link = d.path().join("link.txt");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let err = write_atomic(&link, b"x").unwrap_err();
        assert!(err.contains("symbolic link"), "{err}");
        assert_eq!(std::fs::read(&target).unwrap(), b"keep");
        assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink());

        let err = write_atomic(Path::new("/dev/null"), b"x").unwrap_err();
        assert!(err.contains("not a regular file"), "{err}");
        let err = write_atomic(d.path(), b"x").unwrap_err();
        assert!(err.contains("directory"), "{err}");

        let err = check_output(&target, &[&target]).unwrap_err();
        assert!(err.contains("also an input"), "{err}");
        let other = d.path().join("other.txt");
        check_output(&other, &[&target]).unwrap();
        let err = check_output(&d.path().join("missing/x.txt"), &[]).unwrap_err();
        assert!(err.contains("directory"), "{err}");
    }
}
