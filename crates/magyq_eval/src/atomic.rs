//! [`write_atomic`]: one report or plot written to a temporary file, then renamed.

use std::path::Path;

use magyq_io::IoError;
use magyq_io::publish::stage_bytes;

/// Writes `bytes` to `path` through a temporary file in the same folder (mode 0644 on Unix),
/// so a failed write never leaves a half-written file where a good one was. To publish several
/// outputs together, stage them ([`magyq_io::publish`]) instead.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    stage_bytes(path, bytes).and_then(magyq_io::publish::Staged::publish).map_err(|e| match e {
        IoError::Write { source, .. } | IoError::Publish { source, .. } => source,
        other => std::io::Error::other(other.to_string()),
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn replaces_the_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.md");
        std::fs::write(&p, "old").unwrap();
        super::write_atomic(&p, b"new").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
