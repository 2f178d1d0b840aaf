//! Unpacking an `.fmu` archive into a private temporary directory.
//!
//! Every entry is checked before anything is written: absolute paths, `..` components, backslashes,
//! drive letters and symbolic links are refused (zip-slip), so an archive can never write outside its
//! directory. Sizes are capped ([`UnpackLimits`]): on the size each entry declares, before anything is
//! written, and on the bytes that actually come out of the decompressor, so that a small archive cannot
//! fill the disk (a zip bomb, or an entry that lies about its size).
//!
//! The directory, `<temp>/railbridge-fmu-<pid>-<n>` with mode 0700, is removed when the [`UnpackedFmu`]
//! is dropped: after a normal run, on every error path and while a panic unwinds. A process that dies
//! without unwinding (SIGKILL, an abort) cannot remove it, so each [`unpack`] first removes the unpack
//! directories of processes that are no longer alive; a program that wants its directories removed on
//! SIGINT, SIGTERM or SIGHUP as well calls [`remove_unpacked_on_signals`] once (the CLI does).
//!
//! Part of the FMU loader: its only `unsafe` are two libc calls of the stale sweep (`kill(pid, 0)`,
//! `geteuid`).
#![allow(unsafe_code)]

use std::fs;
use std::io::{self, Read};
use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
use std::path::{Component, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, Once};

/// Prefix of every unpack directory's name in the temporary directory.
pub const DIR_PREFIX: &str = "railbridge-fmu-";

/// One mebibyte, for the limits and their messages.
const MIB: u64 = 1 << 20;

/// Caps on what an archive may unpack to.
///
/// The defaults are 64 MiB per entry and 256 MiB in total. The project's own units unpack to 8.6 MB
/// each (train 8 638 055 bytes, bridge 8 610 193; the largest entry is the shared library, 7.06 MB), so
/// the caps leave room for a binary nine times larger and a unit thirty times larger, while a run of two
/// units can never put more than half a gigabyte into the temporary directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnpackLimits {
    /// Largest unpacked size of one entry, in bytes.
    pub per_entry: u64,
    /// Largest unpacked size of all entries together, in bytes.
    pub total: u64,
}

impl Default for UnpackLimits {
    fn default() -> Self {
        UnpackLimits { per_entry: 64 * MIB, total: 256 * MIB }
    }
}

/// Errors while unpacking an FMU.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    /// The file cannot be read.
    #[error("{path}: cannot read the FMU: {source}")]
    Io {
        /// The archive or the file being written.
        path: String,
        /// The cause.
        source: io::Error,
    },
    /// The file is not a zip archive or is damaged.
    #[error("{path}: not a valid FMU (zip) archive: {message}")]
    Zip {
        /// The archive.
        path: String,
        /// What the zip reader said.
        message: String,
    },
    /// An entry would escape the extraction directory.
    #[error("{path}: refused entry \"{entry}\": {reason} (an FMU's entries must be relative paths inside the archive)")]
    UnsafeEntry {
        /// The archive.
        path: String,
        /// The entry's name as stored.
        entry: String,
        /// Why it is refused.
        reason: &'static str,
    },
    /// An entry, or all entries together, would unpack to more than the limit.
    #[error("{path}: refused entry \"{entry}\": {what} {size}, over the limit of {} {}", limit_text(*limit), if *total { "for all entries together" } else { "per entry" })]
    TooLarge {
        /// The archive.
        path: String,
        /// The entry at which the limit was passed.
        entry: String,
        /// What was measured: "it declares an unpacked size of", "it unpacks to more than", ...
        what: &'static str,
        /// The size measured, as text with its unit.
        size: String,
        /// The limit passed, in bytes.
        limit: u64,
        /// Whether the limit is the total one (else the per-entry one).
        total: bool,
    },
    /// A required file is missing from the archive.
    #[error("{path}: expected {entry} in the archive but it is missing")]
    Missing {
        /// The archive.
        path: String,
        /// The missing entry.
        entry: String,
    },
}

/// "64 MiB", "1.5 MiB" or "300 bytes".
fn mib(bytes: u64) -> String {
    if bytes < MIB {
        format!("{bytes} bytes")
    } else if bytes % MIB == 0 {
        format!("{} MiB", bytes / MIB)
    } else {
        format!("{:.1} MiB", bytes as f64 / MIB as f64)
    }
}

/// "64 MiB (67108864 bytes)", or "1000 bytes" below a mebibyte.
fn limit_text(bytes: u64) -> String {
    if bytes < MIB { mib(bytes) } else { format!("{} ({bytes} bytes)", mib(bytes)) }
}

/// An FMU unpacked into its own temporary directory, removed on drop.
#[derive(Debug)]
pub struct UnpackedFmu {
    dir: PathBuf,
}

impl UnpackedFmu {
    /// The extraction directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `resources/` inside the extraction directory (may not exist).
    pub fn resources(&self) -> PathBuf {
        self.dir.join("resources")
    }

    /// The text of `modelDescription.xml`.
    pub fn model_description(&self) -> Result<String, ArchiveError> {
        let p = self.dir.join("modelDescription.xml");
        fs::read_to_string(&p).map_err(|source| ArchiveError::Io { path: p.display().to_string(), source })
    }
}

impl Drop for UnpackedFmu {
    fn drop(&mut self) {
        let mut live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
        let _ = fs::remove_dir_all(&self.dir);
        live.retain(|d| d != &self.dir);
    }
}

/// The unpack directories of this process that still exist, for the signal handler.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A new private directory `<base>/railbridge-fmu-<pid>-<n>`, registered in [`LIVE`].
fn private_dir(base: &Path) -> io::Result<UnpackedFmu> {
    loop {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = base.join(format!("{DIR_PREFIX}{}-{n}", std::process::id()));
        match fs::DirBuilder::new().mode(0o700).create(&dir) {
            Ok(()) => {
                LIVE.lock().unwrap_or_else(|p| p.into_inner()).push(dir.clone());
                // From here on, Drop removes the directory whatever happens next.
                let out = UnpackedFmu { dir };
                fs::set_permissions(&out.dir, fs::Permissions::from_mode(0o700))?;
                return Ok(out);
            }
            // Left by a dead process with our pid, or (after a pid reuse) by one that is alive: skip it.
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

/// The pid in an unpack directory's name `railbridge-fmu-<pid>-<n>`, or `None` for any other name.
fn owner_pid(name: &str) -> Option<i32> {
    let (pid, n) = name.strip_prefix(DIR_PREFIX)?.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(n)).then(|| pid.parse().ok()).flatten().filter(|&p: &i32| p > 0)
}

/// Whether a process with this pid exists (alive, or a zombie not yet reaped).
fn process_exists(pid: i32) -> bool {
    // SAFETY: kill with signal 0 sends nothing; it only checks that the pid exists and may be signalled.
    let r = unsafe { libc::kill(pid, 0) };
    // EPERM: it exists but belongs to another user.
    r == 0 || io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
}

/// Remove the unpack directories in `base` left by processes that no longer exist (killed with
/// SIGKILL, aborted). Only directories owned by this user with an exact `railbridge-fmu-<pid>-<n>`
/// name are touched; a pid that exists again after a reuse keeps its directory (it is removed once
/// that process is gone). Returns the directories removed.
pub fn remove_stale(base: &Path) -> Vec<PathBuf> {
    let Ok(entries) = fs::read_dir(base) else { return Vec::new() };
    // SAFETY: geteuid has no preconditions and cannot fail.
    let uid = unsafe { libc::geteuid() };
    let me = std::process::id() as i32;
    let mut removed = Vec::new();
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(owner_pid) else { continue };
        let path = e.path();
        let ours = fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir() && m.uid() == uid);
        if ours && pid != me && !process_exists(pid) && fs::remove_dir_all(&path).is_ok() {
            removed.push(path);
        }
    }
    removed
}

/// Remove this process's unpack directories when it receives SIGINT, SIGTERM or SIGHUP, then end it
/// as the signal would have (same exit status). Call once, early, from a program (not from a
/// library: it takes over these signals). Later calls do nothing.
pub fn remove_unpacked_on_signals() -> io::Result<()> {
    static INSTALL: Once = Once::new();
    let mut result = Ok(());
    INSTALL.call_once(|| {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        result = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]).and_then(|mut signals| {
            std::thread::Builder::new().name("railbridge-fmu-cleanup".into()).spawn(move || {
                // The handler only wakes this thread; the removal runs here, outside signal context.
                if let Some(sig) = signals.forever().next() {
                    let live = LIVE.lock().unwrap_or_else(|p| p.into_inner());
                    for d in live.iter() {
                        let _ = fs::remove_dir_all(d);
                    }
                    // Holding the lock, no new directory can appear before the process ends.
                    let _ = signal_hook::low_level::emulate_default_handler(sig);
                    std::process::abort();
                }
            })?;
            Ok(())
        });
    });
    result
}

/// Why an entry name is unsafe, or `None` when it is a plain relative path.
fn unsafe_reason(name: &str) -> Option<&'static str> {
    if name.contains('\\') {
        return Some("it contains a backslash");
    }
    if name.starts_with('/') {
        return Some("it is an absolute path");
    }
    if name.len() >= 2 && name.as_bytes()[1] == b':' {
        return Some("it starts with a drive letter");
    }
    if name.contains('\0') {
        return Some("it contains a NUL byte");
    }
    for c in Path::new(name).components() {
        match c {
            Component::ParentDir => return Some("it contains a '..' component"),
            Component::RootDir | Component::Prefix(_) => return Some("it is an absolute path"),
            _ => {}
        }
    }
    None
}

/// Unpack `fmu` into a new private directory in the temporary directory, with the default limits.
pub fn unpack(fmu: &Path) -> Result<UnpackedFmu, ArchiveError> {
    unpack_with(fmu, &std::env::temp_dir(), UnpackLimits::default())
}

/// Unpack `fmu` into a new private directory under `base` (which must exist), with `limits`.
/// Stale unpack directories of dead processes in `base` are removed first ([`remove_stale`]).
pub fn unpack_with(fmu: &Path, base: &Path, limits: UnpackLimits) -> Result<UnpackedFmu, ArchiveError> {
    remove_stale(base);
    let label = fmu.display().to_string();
    let zip_err = |e: zip::result::ZipError| ArchiveError::Zip { path: label.clone(), message: e.to_string() };
    let file = fs::File::open(fmu).map_err(|source| ArchiveError::Io { path: label.clone(), source })?;
    let mut zip = zip::ZipArchive::new(file).map_err(zip_err)?;
    // Check every entry before writing any: names, links and the declared sizes.
    let mut declared_total = 0u64;
    for i in 0..zip.len() {
        let entry = zip.by_index_raw(i).map_err(zip_err)?;
        let name = entry.name().to_string();
        if let Some(reason) = unsafe_reason(&name) {
            return Err(ArchiveError::UnsafeEntry { path: label, entry: name, reason });
        }
        if entry.unix_mode().is_some_and(|m| m & 0o170000 == 0o120000) {
            return Err(ArchiveError::UnsafeEntry { path: label, entry: name, reason: "it is a symbolic link" });
        }
        let size = entry.size();
        declared_total = declared_total.saturating_add(size);
        let too_large = |what, size: u64, limit, total| ArchiveError::TooLarge { path: label.clone(), entry: name.clone(), what, size: mib(size), limit, total };
        if size > limits.per_entry {
            return Err(too_large("it declares an unpacked size of", size, limits.per_entry, false));
        }
        if declared_total > limits.total {
            return Err(too_large("the entries up to it declare an unpacked size of", declared_total, limits.total, true));
        }
    }
    let out = private_dir(base).map_err(|source| ArchiveError::Io { path: base.display().to_string(), source })?;
    let mut written = 0u64;
    for i in 0..zip.len() {
        let entry = zip.by_index(i).map_err(zip_err)?;
        written += write_entry(entry, &out.dir, &label, written, limits)?;
    }
    if !out.dir.join("modelDescription.xml").is_file() {
        return Err(ArchiveError::Missing { path: label, entry: "modelDescription.xml".into() });
    }
    Ok(out)
}

/// Write one entry under `dir`, never more than the limits allow (`written` bytes are already out).
/// Returns the bytes written.
fn write_entry(mut entry: zip::read::ZipFile<'_, fs::File>, dir: &Path, label: &str, written: u64, limits: UnpackLimits) -> Result<u64, ArchiveError> {
    let name = entry.name().to_string();
    let target = dir.join(&name);
    let io_err = |source| ArchiveError::Io { path: target.display().to_string(), source };
    if entry.is_dir() {
        fs::create_dir_all(&target).map_err(io_err)?;
        return Ok(0);
    }
    if let Some(parent) = target.parent() {
        fs::create_dir_all(parent).map_err(|source| ArchiveError::Io { path: parent.display().to_string(), source })?;
    }
    let declared = entry.size();
    let room = limits.per_entry.min(limits.total.saturating_sub(written));
    let mut f = fs::File::create(&target).map_err(io_err)?;
    // One byte more than the room: reading it proves the entry is larger than its limit.
    let n = io::copy(&mut (&mut entry).take(room.saturating_add(1)), &mut f)
        .map_err(|e| ArchiveError::Zip { path: label.into(), message: format!("entry {name}: {e}") })?;
    if n > room {
        let total = room < limits.per_entry;
        let (what, size) = if total {
            ("the entries up to it unpack to more than", mib(written + room))
        } else {
            ("it unpacks to more than", mib(room))
        };
        let limit = if total { limits.total } else { limits.per_entry };
        return Err(ArchiveError::TooLarge { path: label.into(), entry: name, what, size: format!("{size} (it declares {})", mib(declared)), limit, total });
    }
    if n != declared {
        return Err(ArchiveError::Zip { path: label.into(), message: format!("entry {name}: declares {declared} bytes but unpacks to {n}") });
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// A fresh directory for one test's archives and unpack directories.
    fn test_base(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("railbridge-archive-test-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    fn make_zip(base: &Path, entries: &[(&str, &[u8])]) -> PathBuf {
        let p = base.join("t.fmu");
        let mut w = zip::ZipWriter::new(fs::File::create(&p).unwrap());
        for (name, data) in entries {
            w.start_file(*name, zip::write::SimpleFileOptions::default()).unwrap();
            w.write_all(data).unwrap();
        }
        w.finish().unwrap();
        p
    }

    /// The unpack directories under `base`.
    fn unpack_dirs(base: &Path) -> Vec<String> {
        fs::read_dir(base).unwrap().flatten().filter_map(|e| e.file_name().into_string().ok()).filter(|n| n.starts_with(DIR_PREFIX)).collect()
    }

    #[test]
    fn unpacks_a_plain_archive_and_cleans_up() {
        let base = test_base("plain");
        let p = make_zip(&base, &[("modelDescription.xml", b"<x/>"), ("resources/a/b.txt", b"hi")]);
        let u = unpack_with(&p, &base, UnpackLimits::default()).unwrap();
        let dir = u.dir().to_path_buf();
        assert_eq!(dir.file_name().unwrap().to_str().and_then(owner_pid), Some(std::process::id() as i32));
        assert_eq!(fs::read_to_string(u.resources().join("a/b.txt")).unwrap(), "hi");
        assert_eq!(fs::metadata(&dir).unwrap().permissions().mode() & 0o777, 0o700);
        assert!(LIVE.lock().unwrap().contains(&dir));
        drop(u);
        assert!(!dir.exists() && !LIVE.lock().unwrap().contains(&dir));
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn refuses_zip_slip_entries_before_writing() {
        let base = test_base("slip");
        for (bad, why) in [
            ("../evil.txt", "'..'"),
            ("resources/../../evil.txt", "'..'"),
            ("/tmp/evil.txt", "absolute"),
            ("resources\\evil.txt", "backslash"),
            ("C:/evil.txt", "drive letter"),
        ] {
            let p = make_zip(&base, &[("modelDescription.xml", b"<x/>"), (bad, b"x")]);
            let e = unpack_with(&p, &base, UnpackLimits::default()).unwrap_err().to_string();
            assert!(e.contains(&format!("refused entry \"{bad}\"")) && e.contains(why), "{e}");
            assert!(unpack_dirs(&base).is_empty());
        }
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn not_a_zip_and_missing_description_are_clear_and_leave_nothing() {
        let base = test_base("junk");
        let p = base.join("junk.fmu");
        fs::write(&p, b"this is not a zip").unwrap();
        assert!(unpack_with(&p, &base, UnpackLimits::default()).unwrap_err().to_string().contains("not a valid FMU (zip) archive"));
        let q = make_zip(&base, &[("resources/x", b"x")]);
        // Fails after the entries are written: the directory goes with the error.
        assert!(unpack_with(&q, &base, UnpackLimits::default()).unwrap_err().to_string().contains("expected modelDescription.xml"));
        assert!(unpack_dirs(&base).is_empty(), "{:?}", unpack_dirs(&base));
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn declared_sizes_over_the_limits_are_refused_before_writing() {
        let base = test_base("declared");
        let limits = UnpackLimits { per_entry: 1000, total: 2500 };
        let p = make_zip(&base, &[("modelDescription.xml", b"<x/>"), ("resources/big", &[0u8; 1001])]);
        let e = unpack_with(&p, &base, limits).unwrap_err().to_string();
        assert_eq!(e, format!("{}: refused entry \"resources/big\": it declares an unpacked size of 1001 bytes, over the limit of 1000 bytes per entry", p.display()));
        let p = make_zip(&base, &[("modelDescription.xml", b"<x/>"), ("a", &[0u8; 1000]), ("b", &[0u8; 1000]), ("c", &[0u8; 1000])]);
        let e = unpack_with(&p, &base, limits).unwrap_err().to_string();
        assert!(e.contains("refused entry \"c\": the entries up to it declare an unpacked size of 3004 bytes") && e.contains("for all entries together"), "{e}");
        assert!(unpack_dirs(&base).is_empty());
        // At the limits exactly: accepted.
        let p = make_zip(&base, &[("modelDescription.xml", b"<x/>"), ("a", &[0u8; 1000]), ("b", &[0u8; 1000])]);
        assert!(unpack_with(&p, &base, limits).is_ok());
        fs::remove_dir_all(base).unwrap();
    }

    #[test]
    fn a_mib_figure_is_exact_or_rounded() {
        assert_eq!((mib(300), mib(64 * MIB), mib(3 * MIB / 2)), ("300 bytes".into(), "64 MiB".into(), "1.5 MiB".into()));
    }

    #[test]
    fn stale_directory_names_are_recognised_exactly() {
        assert_eq!(owner_pid("railbridge-fmu-123-4"), Some(123));
        for other in ["railbridge-fmu-123", "railbridge-fmu-x-4", "railbridge-fmu-123-4-5", "railbridge-fmu--4", "railbridge-fmu-0-1", "other-123-4"] {
            assert_eq!(owner_pid(other), None, "{other}");
        }
    }
}
