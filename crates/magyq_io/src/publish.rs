//! Outputs written beside their targets and published together.
//!
//! Every writer of this crate writes to a temporary file in its target's folder and hands back
//! a [`Staged`] output when it is complete (synced to disk, not yet visible under the target's
//! name). [`Staged::publish`] renames one onto its target; an [`OutputSet`] publishes all the
//! outputs of a command together, only once every one of them was written:
//!
//! 1. [`OutputSet::declare`] each target before the run: its folder exists and takes a new file,
//!    it is not a folder or a device, no other target of the set is the same file;
//! 2. [`OutputSet::refuse_inputs`]: no target is one of the inputs (same canonical path, or on
//!    Unix the same device and inode, which catches hard links);
//! 3. [`OutputSet::remove_stale_temporaries`]: temporaries that killed runs left beside the
//!    targets are removed (see [`TemporaryName`] for what is recognised as ours and as stale);
//! 4. [`OutputSet::add`] each [`Staged`] output, then [`OutputSet::commit`]. Dropping the set
//!    (an error on the way) removes every temporary and leaves every existing target as it was.
//!
//! Temporaries are named `.<target name>.magyq-<pid>-<stamp>-<6 random>.tmp`: the pid of the
//! writing process, a stamp that tells two processes with the same pid apart (the time the
//! process first staged a file, nanoseconds since 1970, lowercase hexadecimal) and six random
//! ASCII letters or digits.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use tempfile::{NamedTempFile, TempPath};

use crate::error::IoError;

/// A temporary of another process that is still running is stale after this long without a
/// change (a running magyq writes its temporaries continuously and publishes them within
/// minutes of finishing them).
pub const STALE_AFTER: Duration = Duration::from_secs(24 * 3600);

/// The part of a temporary's name after `.<target name>`.
const MARKER: &str = ".magyq-";
/// How a temporary's name ends.
const SUFFIX: &str = ".tmp";
/// Random characters in a temporary's name.
const RANDOM_CHARS: usize = 6;

/// This process's stamp (nanoseconds since 1970 when it first asked), distinguishing it from an
/// earlier process that had the same pid.
fn own_stamp() -> u64 {
    static STAMP: OnceLock<u64> = OnceLock::new();
    *STAMP.get_or_init(|| {
        SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(1, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
    })
}

/// The folder a target lives in (`.` for a bare file name).
fn folder_of(target: &Path) -> &Path {
    match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The parsed name of one of our temporaries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TemporaryName {
    /// Pid of the process that wrote it.
    pub pid: u32,
    /// That process's stamp.
    pub stamp: u64,
}

impl TemporaryName {
    /// Parses `file_name` as a temporary of the target named `target_name`: exactly
    /// `.<target_name>.magyq-<pid>-<stamp>-<random>.tmp` with a decimal pid (no sign, at most
    /// 10 digits), a lowercase hexadecimal stamp of 1 to 16 digits and 6 ASCII letters or
    /// digits; anything else is not ours.
    pub fn parse(file_name: &str, target_name: &str) -> Option<Self> {
        let rest = file_name.strip_prefix('.')?.strip_prefix(target_name)?.strip_prefix(MARKER)?;
        let rest = rest.strip_suffix(SUFFIX)?;
        let mut parts = rest.split('-');
        let (pid, stamp, random) = (parts.next()?, parts.next()?, parts.next()?);
        if parts.next().is_some() {
            return None;
        }
        let digits = |s: &str, max: usize, ok: fn(&u8) -> bool| {
            !s.is_empty() && s.len() <= max && s.as_bytes().iter().all(ok)
        };
        let lower_hex = |b: &u8| b.is_ascii_digit() || (b'a'..=b'f').contains(b);
        if !digits(pid, 10, u8::is_ascii_digit)
            || !digits(stamp, 16, lower_hex)
            || random.len() != RANDOM_CHARS
            || !random.bytes().all(|b| b.is_ascii_alphanumeric())
        {
            return None;
        }
        Some(Self { pid: pid.parse().ok()?, stamp: u64::from_str_radix(stamp, 16).ok()? })
    }

    /// Why the temporary is stale, or `None` while its writer may still be running: its pid
    /// is this process's with another stamp, or (where the system tells: Linux `/proc`) no
    /// process has its pid, or it was not changed for [`STALE_AFTER`]. This process's own
    /// temporaries are never stale.
    pub fn stale(&self, modified: Option<SystemTime>) -> Option<StaleReason> {
        if self.pid == std::process::id() {
            if self.stamp == own_stamp() {
                return None;
            }
            return Some(StaleReason::NotRunning(self.pid));
        }
        if process_running(self.pid) == Some(false) {
            return Some(StaleReason::NotRunning(self.pid));
        }
        let age = modified.and_then(|m| SystemTime::now().duration_since(m).ok());
        match age {
            Some(a) if a > STALE_AFTER => Some(StaleReason::Old(a)),
            _ => None,
        }
    }
}

/// Whether a process with this pid exists, where the system tells (`None`: unknown).
#[cfg(any(target_os = "linux", target_os = "android"))]
fn process_running(pid: u32) -> Option<bool> {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return None; // /proc not mounted
    }
    Some(proc.join(pid.to_string()).exists())
}

/// Whether a process with this pid exists, where the system tells (`None`: unknown).
#[cfg(not(any(target_os = "linux", target_os = "android")))]
fn process_running(_pid: u32) -> Option<bool> {
    None
}

/// Why a temporary was found stale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StaleReason {
    /// The process that wrote it is not running.
    NotRunning(u32),
    /// It was not changed for this long (more than [`STALE_AFTER`]).
    Old(Duration),
}

impl std::fmt::Display for StaleReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::NotRunning(pid) => write!(f, "its process {pid} is not running"),
            Self::Old(age) => write!(
                f,
                "unchanged for {:.0} h, more than {} h",
                age.as_secs_f64() / 3600.0,
                STALE_AFTER.as_secs() / 3600
            ),
        }
    }
}

/// A stale temporary found beside a target, and what became of it.
#[derive(Debug)]
pub struct StaleTemporary {
    /// The temporary (its target's path as given, with the temporary's file name).
    pub path: PathBuf,
    /// Why it was stale.
    pub reason: StaleReason,
    /// `None` when it was removed, else why removing it failed.
    pub error: Option<std::io::Error>,
}

impl std::fmt::Display for StaleTemporary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.error {
            None => write!(f, "removed stale temporary {} ({})", self.path.display(), self.reason),
            Some(e) => write!(
                f,
                "cannot remove stale temporary {} ({}): {e}",
                self.path.display(),
                self.reason
            ),
        }
    }
}

/// Creates an empty temporary file for `target` in its folder, with our naming (mode 0644 on
/// Unix).
pub(crate) fn temp_file_for(target: &Path) -> Result<NamedTempFile, IoError> {
    let err = |source| IoError::Write { path: target.to_path_buf(), source };
    let name = target.file_name().ok_or_else(|| {
        err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file"))
    })?;
    let prefix =
        format!(".{}{MARKER}{}-{:x}-", name.to_string_lossy(), std::process::id(), own_stamp());
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(SUFFIX).rand_bytes(RANDOM_CHARS);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    builder.tempfile_in(folder_of(target)).map_err(err)
}

/// A complete output in a temporary file beside its target, synced to disk, not yet under the
/// target's name. Dropping it removes the temporary.
#[derive(Debug)]
#[must_use = "a staged output is removed when dropped: publish it, or add it to an OutputSet"]
pub struct Staged {
    target: PathBuf,
    tmp: TempPath,
}

impl Staged {
    /// Syncs a finished temporary of `target` (from [`temp_file_for`]) and closes it.
    pub(crate) fn from_temp(tmp: NamedTempFile, target: &Path) -> Result<Self, IoError> {
        let err = |source| IoError::Write { path: target.to_path_buf(), source };
        tmp.as_file().sync_all().map_err(err)?;
        Ok(Self { target: target.to_path_buf(), tmp: tmp.into_temp_path() })
    }

    /// The target it will be renamed onto.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary file holding it.
    pub fn temporary(&self) -> &Path {
        &self.tmp
    }

    /// Renames the temporary onto the target (replacing it).
    pub fn publish(self) -> Result<(), IoError> {
        let Self { target, tmp } = self;
        tmp.persist(&target).map_err(|e| IoError::Publish {
            path: target,
            source: e.error,
            published: Vec::new(),
        })
    }
}

/// Writes `bytes` as a staged output of `target`.
pub fn stage_bytes(target: &Path, bytes: &[u8]) -> Result<Staged, IoError> {
    let mut tmp = temp_file_for(target)?;
    tmp.write_all(bytes).map_err(|source| IoError::Write { path: target.to_path_buf(), source })?;
    Staged::from_temp(tmp, target)
}

/// Writes `bytes` to `target` through a temporary file in the same folder (mode 0644 on
/// Unix), renamed onto it: a failed write never leaves a half-written file where a good one
/// was. The one atomic write of single files; several outputs of a run are staged and
/// published together ([`OutputSet`]).
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<(), IoError> {
    stage_bytes(target, bytes)?.publish()
}

/// Which file a path is: its canonical path (for a file that does not exist yet, the canonical
/// folder joined with the name) and, on Unix, the device and inode of an existing file.
#[derive(Debug, Clone)]
struct FileIdentity {
    canonical: PathBuf,
    inode: Option<(u64, u64)>,
}

impl FileIdentity {
    /// The identity of an existing file or folder (`None` if it cannot be resolved).
    fn existing(path: &Path) -> Option<Self> {
        let meta = std::fs::metadata(path).ok()?;
        Some(Self { canonical: std::fs::canonicalize(path).ok()?, inode: inode(&meta) })
    }

    fn same(&self, other: &Self) -> bool {
        self.canonical == other.canonical
            || matches!((self.inode, other.inode), (Some(a), Some(b)) if a == b)
    }
}

#[cfg(unix)]
fn inode(meta: &std::fs::Metadata) -> Option<(u64, u64)> {
    use std::os::unix::fs::MetadataExt;
    Some((meta.dev(), meta.ino()))
}

#[cfg(not(unix))]
fn inode(_meta: &std::fs::Metadata) -> Option<(u64, u64)> {
    None
}

/// One declared target.
#[derive(Debug)]
struct Target {
    path: PathBuf,
    identity: FileIdentity,
}

/// The outputs of one command: declared and checked before the run, staged while it runs,
/// published together by [`Self::commit`]. See the [module documentation](self).
#[derive(Debug, Default)]
pub struct OutputSet {
    targets: Vec<Target>,
    staged: Vec<Staged>,
}

impl OutputSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares `target` as an output: its folder must exist and take a new file (a temporary
    /// is created there and removed again), it must not be a folder or anything but a regular
    /// file, and no target declared before may be the same file.
    pub fn declare(&mut self, target: &Path) -> Result<(), IoError> {
        let bad = |reason: String| IoError::OutputPath { path: target.to_path_buf(), reason };
        let Some(name) = target.file_name() else {
            return Err(bad("names no file".into()));
        };
        if let Ok(meta) = std::fs::metadata(target) {
            if meta.is_dir() {
                return Err(bad("is a folder; name a file".into()));
            }
            if !meta.is_file() {
                return Err(bad("exists and is not a regular file (a device or a pipe?)".into()));
            }
        }
        let folder = folder_of(target);
        match std::fs::metadata(folder) {
            Ok(m) if m.is_dir() => {}
            Ok(_) => return Err(bad(format!("{} is not a folder", folder.display()))),
            Err(_) => return Err(bad(format!("folder {} does not exist", folder.display()))),
        }
        let probe = temp_file_for(target).map_err(|e| match e {
            IoError::Write { source, .. } => {
                bad(format!("cannot create a file in {}: {source}", folder.display()))
            }
            other => other,
        })?;
        drop(probe);
        let identity = match FileIdentity::existing(target) {
            Some(id) => id,
            None => {
                let canonical = std::fs::canonicalize(folder)
                    .map_err(|e| bad(format!("cannot resolve folder {}: {e}", folder.display())))?;
                FileIdentity { canonical: canonical.join(name), inode: None }
            }
        };
        if let Some(t) = self.targets.iter().find(|t| t.identity.same(&identity)) {
            return Err(bad(format!("is the same file as the output {}", t.path.display())));
        }
        self.targets.push(Target { path: target.to_path_buf(), identity });
        Ok(())
    }

    /// The declared targets, in declaration order.
    pub fn targets(&self) -> impl Iterator<Item = &Path> {
        self.targets.iter().map(|t| t.path.as_path())
    }

    /// Fails when a declared target is one of `inputs` (same file: canonical path, or device and
    /// inode on Unix). Inputs that do not exist are skipped (reading them fails later).
    pub fn refuse_inputs<P: AsRef<Path>>(
        &self,
        inputs: impl IntoIterator<Item = P>,
    ) -> Result<(), IoError> {
        for input in inputs {
            let input = input.as_ref();
            let Some(id) = FileIdentity::existing(input) else { continue };
            if let Some(t) = self.targets.iter().find(|t| t.identity.same(&id)) {
                return Err(IoError::OutputIsInput {
                    output: t.path.clone(),
                    input: input.to_path_buf(),
                });
            }
        }
        Ok(())
    }

    /// Removes the stale temporaries of our naming beside every declared target (see
    /// [`TemporaryName::stale`]) and reports each; a file that does not match the naming
    /// exactly, or is not a regular file, is never touched.
    pub fn remove_stale_temporaries(&self) -> Vec<StaleTemporary> {
        let mut found = Vec::new();
        for t in &self.targets {
            let Some(name) = t.path.file_name().and_then(|n| n.to_str()) else { continue };
            let folder = folder_of(&t.path);
            let Ok(entries) = std::fs::read_dir(folder) else { continue };
            let mut stale: Vec<(PathBuf, StaleReason)> = entries
                .filter_map(Result::ok)
                .filter_map(|e| {
                    let file_name = e.file_name();
                    let parsed = TemporaryName::parse(file_name.to_str()?, name)?;
                    let meta = e.metadata().ok().filter(std::fs::Metadata::is_file)?;
                    let reason = parsed.stale(meta.modified().ok())?;
                    Some((t.path.with_file_name(file_name), reason))
                })
                .collect();
            stale.sort_by(|a, b| a.0.cmp(&b.0));
            for (path, reason) in stale {
                let error = std::fs::remove_file(&path).err();
                found.push(StaleTemporary { path, reason, error });
            }
        }
        found
    }

    /// Adds a finished output; its target must have been declared.
    pub fn add(&mut self, staged: Staged) -> Result<(), IoError> {
        let known = self.targets.iter().any(|t| t.path == staged.target);
        if !known {
            return Err(IoError::InvalidOutput {
                path: staged.target.clone(),
                reason: "not declared as an output of this run".into(),
            });
        }
        if self.staged.iter().any(|s| s.target == staged.target) {
            return Err(IoError::InvalidOutput {
                path: staged.target.clone(),
                reason: "written twice in one run".into(),
            });
        }
        self.staged.push(staged);
        Ok(())
    }

    /// Renames every staged output onto its target, in the order they were added; returns the
    /// targets. Called only once everything was written, so a failure here means a rename
    /// failed (the target was replaced by a folder meanwhile, say): the error names it and the
    /// outputs already in place, and the remaining temporaries are removed.
    pub fn commit(self) -> Result<Vec<PathBuf>, IoError> {
        let mut published = Vec::with_capacity(self.staged.len());
        for s in self.staged {
            let Staged { target, tmp } = s;
            match tmp.persist(&target) {
                Ok(()) => published.push(target),
                Err(e) => {
                    return Err(IoError::Publish { path: target, source: e.error, published });
                }
            }
        }
        Ok(published)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type R = Result<(), Box<dyn std::error::Error>>;

    fn write(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
        std::fs::write(path, bytes)
    }

    fn names(dir: &Path) -> std::io::Result<Vec<String>> {
        let mut v = Vec::new();
        for e in std::fs::read_dir(dir)? {
            v.push(e?.file_name().to_string_lossy().into_owned());
        }
        v.sort();
        Ok(v)
    }

    /// The error of `r`, or a test failure when it succeeded.
    fn error<T>(r: Result<T, IoError>) -> Result<IoError, Box<dyn std::error::Error>> {
        r.err().ok_or_else(|| "expected an error".into())
    }

    #[test]
    fn write_atomic_replaces_the_file_or_leaves_it_and_no_temporary() -> R {
        let dir = tempfile::tempdir()?;
        let p = dir.path().join("a.md");
        write(&p, b"old")?;
        write_atomic(&p, b"new")?;
        assert_eq!(std::fs::read_to_string(&p)?, "new");
        assert_eq!(names(dir.path())?, ["a.md"]);
        // a target that cannot be replaced (a folder with a file in it): an error naming it,
        // the folder as it was, no temporary left
        let busy = dir.path().join("busy");
        std::fs::create_dir(&busy)?;
        write(&busy.join("keep"), b"kept")?;
        let e = error(write_atomic(&busy, b"new"))?;
        assert!(matches!(&e, IoError::Publish { path, .. } if *path == busy), "{e}");
        assert_eq!(std::fs::read_to_string(busy.join("keep"))?, "kept");
        assert_eq!(names(dir.path())?, ["a.md", "busy"]);
        // no folder to write in: nothing created
        let e = error(write_atomic(&dir.path().join("no/such.md"), b"x"))?;
        assert!(matches!(e, IoError::Write { .. }), "{e}");
        assert_eq!(names(dir.path())?, ["a.md", "busy"]);
        Ok(())
    }

    #[test]
    fn temporaries_carry_the_target_name_pid_and_stamp_and_parse_back() -> R {
        let dir = tempfile::tempdir()?;
        let target = dir.path().join("out.csv");
        let tmp = temp_file_for(&target)?;
        let name = tmp.path().file_name().and_then(|n| n.to_str()).ok_or("utf-8 name")?;
        let parsed = TemporaryName::parse(name, "out.csv").ok_or(format!("not parsed: {name}"))?;
        assert_eq!(parsed, TemporaryName { pid: std::process::id(), stamp: own_stamp() });
        assert_eq!(parsed.stale(Some(SystemTime::now() - 2 * STALE_AFTER)), None, "ours: live");
        assert_eq!(TemporaryName::parse(name, "out.cs"), None);
        assert_eq!(TemporaryName::parse(name, "ut.csv"), None);
        Ok(())
    }

    #[test]
    fn only_the_exact_naming_is_ours() {
        let t = "a.csv";
        assert!(TemporaryName::parse(".a.csv.magyq-12-abc-Ab3dE9.tmp", t).is_some());
        for not_ours in [
            "a.csv.magyq-12-abc-Ab3dE9.tmp",
            ".a.csv.magyq-12-abc-Ab3dE.tmp",
            ".a.csv.magyq-12-abc-Ab3dE99.tmp",
            ".a.csv.magyq-12-abc-Ab3d_9.tmp",
            ".a.csv.magyq-12-ABC-Ab3dE9.tmp",
            ".a.csv.magyq-12-abg-Ab3dE9.tmp",
            ".a.csv.magyq--12-abc-Ab3dE9.tmp",
            ".a.csv.magyq-+12-abc-Ab3dE9.tmp",
            ".a.csv.magyq-12345678901-abc-Ab3dE9.tmp",
            ".a.csv.magyq-12-abc-Ab3dE9-x.tmp",
            ".a.csv.magyq-12-abc-Ab3dE9.tmp.x",
            ".a.csv.magyq-12-abc-Ab3dE9",
            ".b.csv.magyq-12-abc-Ab3dE9.tmp",
            ".a.csv.Ab3dE9.tmp",
            ".a.csv.magyq-12-11112222333344445-Ab3dE9.tmp",
        ] {
            assert!(TemporaryName::parse(not_ours, t).is_none(), "{not_ours}");
        }
    }

    #[test]
    fn staleness_by_pid_and_by_age() {
        let now = SystemTime::now();
        let me = std::process::id();
        let earlier_me = TemporaryName { pid: me, stamp: own_stamp() ^ 1 };
        assert_eq!(earlier_me.stale(Some(now)), Some(StaleReason::NotRunning(me)));
        if process_running(me) == Some(true) {
            // an impossible pid (beyond Linux's limit of 2^22)
            let gone = TemporaryName { pid: u32::MAX, stamp: 1 };
            assert_eq!(gone.stale(Some(now)), Some(StaleReason::NotRunning(u32::MAX)));
        }
        // pid 1 always runs where the system can tell; elsewhere unknown: only the age counts
        let init = TemporaryName { pid: 1, stamp: 1 };
        assert_eq!(init.stale(Some(now)), None);
        assert_eq!(init.stale(None), None);
        let old = now - STALE_AFTER - Duration::from_secs(60);
        assert!(matches!(init.stale(Some(old)), Some(StaleReason::Old(_))));
    }

    #[test]
    fn outputs_appear_together_at_commit_and_not_at_all_when_dropped() -> R {
        let dir = tempfile::tempdir()?;
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.svg"));
        write(&a, b"old a")?;
        let mut set = OutputSet::new();
        set.declare(&a)?;
        set.declare(&b)?;
        set.add(stage_bytes(&a, b"new a")?)?;
        assert_eq!(std::fs::read(&a)?, b"old a", "not before the commit");
        drop(set);
        assert_eq!(std::fs::read(&a)?, b"old a");
        assert_eq!(names(dir.path())?, ["a.csv"], "temporaries removed");

        let mut set = OutputSet::new();
        set.declare(&a)?;
        set.declare(&b)?;
        set.add(stage_bytes(&a, b"new a")?)?;
        set.add(stage_bytes(&b, b"new b")?)?;
        assert_eq!(set.commit()?, [a.clone(), b.clone()]);
        assert_eq!(std::fs::read(&a)?, b"new a");
        assert_eq!(std::fs::read(&b)?, b"new b");
        assert_eq!(names(dir.path())?, ["a.csv", "b.svg"]);
        Ok(())
    }

    #[test]
    fn a_failed_rename_names_the_outputs_already_in_place() -> R {
        let dir = tempfile::tempdir()?;
        let (a, b) = (dir.path().join("a.csv"), dir.path().join("b.svg"));
        let mut set = OutputSet::new();
        set.declare(&a)?;
        set.declare(&b)?;
        set.add(stage_bytes(&a, b"new a")?)?;
        set.add(stage_bytes(&b, b"new b")?)?;
        // after the checks, something puts a non-empty folder where b goes
        std::fs::create_dir(&b)?;
        write(&b.join("x"), b"")?;
        let e = error(set.commit())?;
        assert!(
            matches!(&e, IoError::Publish { published, .. } if published.as_slice() == std::slice::from_ref(&a))
        );
        assert!(e.to_string().contains("already in place"), "{e}");
        assert_eq!(names(dir.path())?, ["a.csv", "b.svg"], "the other temporary removed");
        Ok(())
    }

    #[test]
    fn undeclared_or_twice_written_outputs_are_errors() -> R {
        let dir = tempfile::tempdir()?;
        let a = dir.path().join("a.csv");
        let mut set = OutputSet::new();
        assert!(matches!(error(set.add(stage_bytes(&a, b"x")?))?, IoError::InvalidOutput { .. }));
        set.declare(&a)?;
        set.add(stage_bytes(&a, b"x")?)?;
        assert!(matches!(error(set.add(stage_bytes(&a, b"y")?))?, IoError::InvalidOutput { .. }));
        assert_eq!(names(dir.path())?.len(), 1, "the rejected one is removed");
        drop(set);
        assert_eq!(names(dir.path())?, Vec::<String>::new());
        Ok(())
    }

    #[test]
    fn declare_checks_folder_kind_and_duplicates() -> R {
        let dir = tempfile::tempdir()?;
        let d = dir.path();
        std::fs::create_dir(d.join("sub"))?;
        let mut set = OutputSet::new();
        let e = error(set.declare(&d.join("nope/x.csv")))?.to_string();
        assert!(e.contains("nope") && e.contains("does not exist"), "{e}");
        let e = error(set.declare(&d.join("sub")))?.to_string();
        assert!(e.contains("is a folder"), "{e}");
        write(&d.join("f"), b"")?;
        let e = error(set.declare(&d.join("f/x.csv")))?.to_string();
        assert!(e.contains("is not a folder"), "{e}");
        set.declare(&d.join("x.csv"))?;
        let e = error(set.declare(&d.join("sub/../x.csv")))?.to_string();
        assert!(e.contains("same file as the output"), "{e}");
        #[cfg(unix)]
        {
            let e = error(set.declare(Path::new("/dev/null")))?.to_string();
            assert!(e.contains("not a regular file"), "{e}");
        }
        assert_eq!(names(d)?, ["f", "sub"], "the probes left nothing");
        Ok(())
    }

    #[test]
    fn inputs_are_refused_by_path_link_and_inode() -> R {
        let dir = tempfile::tempdir()?;
        let d = dir.path();
        write(&d.join("in.csv"), b"recording")?;
        let mut set = OutputSet::new();
        set.declare(&d.join("out.csv"))?;
        set.refuse_inputs([d.join("in.csv"), d.join("missing.csv")])?;
        let mut set = OutputSet::new();
        set.declare(&d.join(".").join("in.csv"))?;
        let e = error(set.refuse_inputs([d.join("in.csv")]))?;
        assert!(matches!(e, IoError::OutputIsInput { .. }), "{e}");
        #[cfg(unix)]
        {
            std::fs::hard_link(d.join("in.csv"), d.join("hard.csv"))?;
            std::os::unix::fs::symlink(d.join("in.csv"), d.join("soft.csv"))?;
            for out in ["hard.csv", "soft.csv"] {
                let mut set = OutputSet::new();
                set.declare(&d.join(out))?;
                let e = error(set.refuse_inputs([d.join("in.csv")]))?.to_string();
                assert!(e.contains(out) && e.contains("in.csv"), "{e}");
            }
        }
        assert_eq!(std::fs::read(d.join("in.csv"))?, b"recording");
        Ok(())
    }

    #[test]
    fn stale_temporaries_beside_targets_are_removed_and_nothing_else() -> R {
        let dir = tempfile::tempdir()?;
        let d = dir.path();
        let me = std::process::id();
        let stale = format!(".out.csv.magyq-{me}-{:x}-Ab3dE9.tmp", own_stamp() ^ 1);
        let live = temp_file_for(&d.join("out.csv"))?;
        let other_target = format!(".in.csv.magyq-{me}-{:x}-Ab3dE9.tmp", own_stamp() ^ 1);
        let not_ours = ".out.csv.magyq-1-1-Ab3dE.tmp";
        for n in [stale.as_str(), other_target.as_str(), not_ours] {
            write(&d.join(n), b"x")?;
        }
        std::fs::create_dir(d.join(format!(".out.csv.magyq-{me}-1-Zz9Zz9.tmp")))?;
        let mut set = OutputSet::new();
        set.declare(&d.join("out.csv"))?;
        let removed = set.remove_stale_temporaries();
        assert_eq!(removed.len(), 1, "{removed:?}");
        assert_eq!(removed[0].path, d.join(&stale));
        assert!(removed[0].error.is_none());
        assert!(removed[0].to_string().starts_with("removed stale temporary "));
        assert!(!d.join(&stale).exists());
        assert!(live.path().exists(), "this process's temporary is live");
        assert!(d.join(&other_target).exists() && d.join(not_ours).exists());
        Ok(())
    }
}
