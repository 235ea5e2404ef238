//! Atomic file and directory writes, and the rule that jetflex replaces only what it wrote.
//!
//! Every output directory carries a marker file, [`MARKER`], listing the files and directories
//! jetflex put there (with their sizes). An existing output path is replaced only when it is
//! provably jetflex's own: an empty directory, or a directory whose every entry is listed in its
//! marker with the size jetflex wrote. Anything else (a directory without a marker, a file a user
//! added or changed, a regular file given where a directory is expected) is a [`Error::NotOurs`]
//! refusal, and nothing is touched.
//!
//! A run stages its directory beside the target (`.NAME.partial-PID-SEQ`) and renames it into
//! place at the end. A staging directory left by a process that died (`kill -9`, power loss) is
//! removed by the next run into the same target, once that process is gone (PID check) and the
//! directory carries jetflex's marker.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::error::{Error, Result};

/// The marker file in every directory jetflex writes: JSON with the tool, its version, the
/// command, and every file (with its size in bytes) and directory jetflex put there.
pub const MARKER: &str = ".jetflex";

fn io<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> Error + 'a {
    move |source| Error::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

/// A per-process sequence, so that two stagings (or temporary files) of one process never share
/// a name.
fn next_seq() -> usize {
    static SEQ: AtomicUsize = AtomicUsize::new(0);
    SEQ.fetch_add(1, Ordering::Relaxed)
}

fn parent_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so
/// readers see the old file or the whole new one, never a part. It does not check who wrote an
/// existing `path`: callers writing to a path the user named check [`may_replace_file`] first.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = parent_of(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}-{}", std::process::id(), next_seq()));
    let result = std::fs::write(&tmp, bytes)
        .map_err(|e| {
            let action = match e.kind() {
                std::io::ErrorKind::StorageFull | std::io::ErrorKind::FileTooLarge => {
                    "cannot write file (free some disk space or raise the file-size limit, or write elsewhere with --out)"
                }
                _ => "cannot write file",
            };
            io(path, action)(e)
        })
        .and_then(|()| {
            std::fs::rename(&tmp, path).map_err(io(path, "cannot move file into place"))
        });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Fails unless `path` may be replaced by a file jetflex writes: it does not exist, or it is a
/// regular file for which `ours` says jetflex wrote it (e.g. a PNG carrying jetflex's `Software`
/// text, [`super::png_is_ours`]). `what` names the kind of file for the message ("PNG").
pub fn may_replace_file(path: &Path, what: &str, ours: impl FnOnce(&Path) -> bool) -> Result<()> {
    let refuse = |reason: String| {
        Err(Error::NotOurs {
            path: path.to_path_buf(),
            reason,
        })
    };
    match std::fs::symlink_metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io(path, "cannot inspect output path")(e)),
        Ok(m) if m.is_dir() => refuse("is a directory, not a file".into()),
        Ok(m) if !m.is_file() => refuse("exists and is not a regular file".into()),
        Ok(_) if ours(path) => Ok(()),
        Ok(_) => refuse(format!("exists and is not a {what} jetflex wrote")),
    }
}

/// What a marker file holds.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Marker {
    /// Always "jetflex".
    tool: String,
    /// The version that wrote the directory.
    version: String,
    /// What wrote it, e.g. `jetflex run scenes/model_d.toml`.
    command: String,
    /// Every file jetflex wrote (path relative to the directory, `/`-separated) and its size.
    files: BTreeMap<String, u64>,
    /// Every subdirectory jetflex made.
    dirs: Vec<String>,
    /// Files jetflex rewrites while it works (a search's journal), whose size the marker cannot
    /// follow (a kill may land between the file's rename and the marker's): name → the text the
    /// file must start with to be jetflex's.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    growing: BTreeMap<String, String>,
}

impl Marker {
    fn new(command: &str) -> Self {
        Self {
            tool: "jetflex".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            command: command.into(),
            ..Self::default()
        }
    }

    fn read(dir: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(dir.join(MARKER)).ok()?;
        serde_json::from_str::<Marker>(&text)
            .ok()
            .filter(|m| m.tool == "jetflex")
    }

    fn write(&self, dir: &Path) -> Result<()> {
        let json = serde_json::to_string_pretty(self).expect("a marker always serialises") + "\n";
        write_atomic(&dir.join(MARKER), json.as_bytes())
    }
}

/// One entry found under a directory.
enum Entry {
    File(u64),
    Dir,
    /// A symlink, socket, fifo: never something jetflex writes.
    Other,
}

/// Every entry under `dir` except its top-level marker, by relative `/`-separated path.
fn walk(dir: &Path) -> std::io::Result<BTreeMap<String, Entry>> {
    fn go(root: &Path, rel: &str, out: &mut BTreeMap<String, Entry>) -> std::io::Result<()> {
        for e in std::fs::read_dir(root.join(rel))? {
            let e = e?;
            let name = e.file_name().to_string_lossy().into_owned();
            let path = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            if path == MARKER {
                continue;
            }
            let m = std::fs::symlink_metadata(e.path())?;
            if m.is_dir() {
                out.insert(path.clone(), Entry::Dir);
                go(root, &path, out)?;
            } else if m.is_file() {
                out.insert(path, Entry::File(m.len()));
            } else {
                out.insert(path, Entry::Other);
            }
        }
        Ok(())
    }
    let mut out = BTreeMap::new();
    go(dir, "", &mut out)?;
    Ok(out)
}

/// Why `dir` (an existing directory) is not provably jetflex's, or `None` when it is: empty, or
/// every entry listed in its marker with the size jetflex wrote.
fn not_ours_reason(dir: &Path) -> std::io::Result<Option<String>> {
    let entries = walk(dir)?;
    let marker = Marker::read(dir);
    if entries.is_empty() && (marker.is_some() || !dir.join(MARKER).exists()) {
        return Ok(None);
    }
    let Some(marker) = marker else {
        return Ok(Some(
            "is a directory jetflex did not write (it is not empty and has no .jetflex marker)"
                .into(),
        ));
    };
    let foreign: Vec<&str> = entries
        .iter()
        .filter(|(path, e)| match e {
            Entry::File(len) => {
                marker.files.get(*path) != Some(len)
                    && !marker
                        .growing
                        .get(*path)
                        .is_some_and(|head| starts_with(&dir.join(path), head))
            }
            Entry::Dir => !marker.dirs.iter().any(|d| d == *path),
            Entry::Other => true,
        })
        .map(|(p, _)| p.as_str())
        .collect();
    Ok(match foreign.as_slice() {
        [] => None,
        [one] => Some(format!(
            "holds `{one}`, which jetflex did not write (or which was changed since)"
        )),
        [first, rest @ ..] => Some(format!(
            "holds `{first}` and {} more entries jetflex did not write (or which were changed since)",
            rest.len()
        )),
    })
}

/// Fails unless jetflex may replace `target` with a directory: it does not exist, or it is a
/// directory that is empty or provably jetflex's own (see the module docs).
pub fn may_replace_dir(target: &Path) -> Result<()> {
    let refuse = |reason: String| {
        Err(Error::NotOurs {
            path: target.to_path_buf(),
            reason,
        })
    };
    match std::fs::symlink_metadata(target) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(io(target, "cannot inspect output directory")(e)),
        Ok(m) if m.file_type().is_symlink() => refuse("is a symbolic link".into()),
        Ok(m) if !m.is_dir() => refuse("exists and is not a directory".into()),
        Ok(_) => match not_ours_reason(target) {
            Ok(None) => Ok(()),
            Ok(Some(reason)) => refuse(reason),
            // The directory vanished while it was read: another run moved it away.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(io(target, "cannot read output directory")(e)),
        },
    }
}

/// Fails unless jetflex may write the files `names` (relative to `dir`) into the existing
/// directory `dir`: each is absent, or listed in `dir`'s marker with its current size.
pub fn may_replace_in(dir: &Path, names: &[&str]) -> Result<()> {
    let marker = Marker::read(dir);
    for name in names {
        let path = dir.join(name);
        let len = match std::fs::symlink_metadata(&path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
            Err(e) => return Err(io(&path, "cannot inspect output file")(e)),
            Ok(m) if m.is_file() => m.len(),
            Ok(_) => u64::MAX,
        };
        if marker.as_ref().and_then(|m| m.files.get(*name)) != Some(&len) {
            return Err(Error::NotOurs {
                path,
                reason: "exists and is not a file jetflex wrote".into(),
            });
        }
    }
    Ok(())
}

/// Makes `dir` a fresh, empty jetflex directory written by `command` (its marker in place):
/// an existing `dir` is removed first, but only when it is empty or provably jetflex's
/// ([`may_replace_dir`]); anything else is refused, untouched. For outputs that must live in
/// place while they grow (a search's journal), where [`StagedDir`] cannot be used.
pub fn fresh_dir(dir: &Path, command: &str) -> Result<()> {
    may_replace_dir(dir)?;
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(io(dir, "cannot clear output directory"))?;
    }
    std::fs::create_dir_all(dir).map_err(io(dir, "cannot create output directory"))?;
    Marker::new(command).write(dir)
}

/// Makes sure `dir` is a jetflex directory (written by `command`) that other processes may be
/// writing into too (the shards of one job array): a directory that already carries jetflex's
/// marker is taken as it is; otherwise it must be absent or empty (or provably jetflex's), and
/// it is created with a marker of its own. Nothing else is touched.
pub fn marked_dir(dir: &Path, command: &str) -> Result<()> {
    let marked = || Marker::read(dir).is_some();
    if marked() {
        return Ok(());
    }
    // Another shard of the array may be half-way through making it: its marker still a
    // temporary file, or its `shards/` made. The marker is read again after the scan, as it
    // may land meanwhile (as the sweep's shards do, `sweep::shard`).
    if !only_in_flight(dir) && !marked() {
        may_replace_dir(dir)?;
    }
    std::fs::create_dir_all(dir).map_err(io(dir, "cannot create output directory"))?;
    locked(dir, || {
        if !marked() {
            Marker::new(command).write(dir)?;
        }
        Ok(())
    })
}

/// Whether `dir` is absent or holds only what the shards of one array write before its marker
/// is in place: temporary files of [`write_atomic`] (`.NAME.tmp-PID-N`) and a `shards/` of
/// subdirectories, each empty, marked or holding such temporary files.
fn only_in_flight(dir: &Path) -> bool {
    let temp = |e: &std::fs::DirEntry| {
        let n = e.file_name().to_string_lossy().into_owned();
        n.starts_with('.') && n.contains(".tmp-") && e.file_type().is_ok_and(|t| t.is_file())
    };
    let Ok(top) = std::fs::read_dir(dir) else {
        // Absent (or vanished): nothing of a user's to protect.
        return !dir.exists();
    };
    top.flatten().all(|e| {
        if temp(&e) {
            return true;
        }
        if e.file_name() != "shards" || !e.file_type().is_ok_and(|t| t.is_dir()) {
            return false;
        }
        let Ok(shards) = std::fs::read_dir(e.path()) else {
            return false;
        };
        shards.flatten().all(|s| {
            s.file_type().is_ok_and(|t| t.is_dir())
                && std::fs::read_dir(s.path())
                    .is_ok_and(|inner| inner.flatten().all(|f| temp(&f) || f.file_name() == MARKER))
        })
    })
}

/// Runs `f` holding an exclusive lock on the directory `dir` (`flock` on it, where there is
/// one), so that the shards of one array, which may start at the same instant, read, change and
/// write its marker one at a time and none loses another's entry.
fn locked<T>(dir: &Path, f: impl FnOnce() -> Result<T>) -> Result<T> {
    #[cfg(unix)]
    {
        use std::os::unix::io::AsRawFd as _;
        let handle = match std::fs::File::open(dir) {
            Ok(h) => h,
            // No directory, no marker to guard: what `f` does there needs no lock.
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return f(),
            Err(e) => return Err(io(dir, "cannot open output directory")(e)),
        };
        // SAFETY: `flock` on a descriptor this function owns; the lock goes with it, closed
        // when `handle` drops after `f`.
        let rc = unsafe { libc::flock(handle.as_raw_fd(), libc::LOCK_EX) };
        if rc != 0 {
            return Err(io(dir, "cannot lock output directory")(
                std::io::Error::last_os_error(),
            ));
        }
        let out = f();
        drop(handle);
        out
    }
    #[cfg(not(unix))]
    f()
}

/// Checks that `dir` is a directory jetflex wrote (it carries jetflex's marker and nothing
/// unlisted), to go on writing into it (a resumed search).
pub fn reopen_dir(dir: &Path) -> Result<()> {
    if Marker::read(dir).is_none() {
        return Err(Error::NotOurs {
            path: dir.to_path_buf(),
            reason: "has no .jetflex marker, so it is not an output of jetflex to resume".into(),
        });
    }
    may_replace_dir(dir)
}

/// Whether the file at `path` starts with `head`.
fn starts_with(path: &Path, head: &str) -> bool {
    use std::io::Read as _;
    let mut buf = vec![0u8; head.len()];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut buf))
        .is_ok_and(|()| buf == head.as_bytes())
}

/// Records in `dir`'s marker that jetflex keeps rewriting the file `name` (a journal): it is
/// jetflex's whatever its size, as long as it starts with `head`.
pub fn record_growing_in(dir: &Path, name: &str, head: &str) -> Result<()> {
    locked(dir, || {
        let Some(mut marker) = Marker::read(dir) else {
            return Ok(());
        };
        marker.growing.insert(name.to_string(), head.to_string());
        marker.write(dir)
    })
}

/// Records the subdirectory `name` of `dir` (just made by jetflex) in `dir`'s marker.
pub fn record_dir_in(dir: &Path, name: &str) -> Result<()> {
    locked(dir, || {
        let Some(mut marker) = Marker::read(dir) else {
            return Ok(());
        };
        if !marker.dirs.iter().any(|d| d == name) {
            marker.dirs.push(name.to_string());
        }
        marker.write(dir)
    })
}

/// Records the files `names` (relative to `dir`, just written by jetflex) in `dir`'s marker, so
/// that a later command may replace them. A directory without a marker is not jetflex's: it gets
/// none.
pub fn record_in(dir: &Path, names: &[&str]) -> Result<()> {
    locked(dir, || {
        let Some(mut marker) = Marker::read(dir) else {
            return Ok(());
        };
        for name in names {
            let path = dir.join(name);
            let len = std::fs::metadata(&path)
                .map_err(io(&path, "cannot inspect output file"))?
                .len();
            marker.files.insert((*name).to_string(), len);
        }
        marker.write(dir)
    })
}

/// Whether process `pid` may still be running (a PID that cannot be checked counts as alive).
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return true;
        };
        // SAFETY: signal 0 only checks that the process exists; nothing is delivered.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(libc::ESRCH)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Removes the staging (`.NAME.partial-PID-…`) and replaced (`.NAME.old-PID-…`) directories that
/// runs into `parent/NAME` left behind when they died: only those whose process is gone and that
/// carry jetflex's marker. A replaced directory whose target is missing (the run died between
/// its two renames) is moved back into place instead. Returns how many were cleaned up.
fn clean_stale(parent: &Path, name: &str) -> usize {
    let Ok(entries) = std::fs::read_dir(parent) else {
        return 0;
    };
    let prefixes = [format!(".{name}.partial-"), format!(".{name}.old-")];
    let mut removed = 0;
    for e in entries.flatten() {
        let file = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = prefixes.iter().find_map(|p| file.strip_prefix(p.as_str())) else {
            continue;
        };
        let Ok(pid) = rest.split('-').next().unwrap_or("").parse::<u32>() else {
            continue;
        };
        let path = e.path();
        if pid == std::process::id()
            || process_alive(pid)
            || !std::fs::symlink_metadata(&path).is_ok_and(|m| m.is_dir())
            || Marker::read(&path).is_none()
        {
            continue;
        }
        // A run that died between moving the old output aside and moving its own into place
        // left the target missing: the old output goes back, it is not deleted.
        let target = parent.join(name);
        if file.contains(".old-") && std::fs::symlink_metadata(&target).is_err() {
            if std::fs::rename(&path, &target).is_ok() {
                removed += 1;
            }
            continue;
        }
        if std::fs::remove_dir_all(&path).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// An output directory being written: files go to a hidden staging directory beside the target,
/// which [`StagedDir::commit`] renames into place (replacing an older run's directory). Dropped
/// without commit, the staging directory is removed and the target is left as it was.
#[derive(Debug)]
pub struct StagedDir {
    target: PathBuf,
    staging: PathBuf,
    command: String,
    /// Parent directories this staging created, deepest first.
    created: Vec<PathBuf>,
    committed: bool,
}

impl StagedDir {
    /// Starts staging output for `target`, written by `command` (recorded in the marker, e.g.
    /// `jetflex run scenes/model_d.toml`). Fails with [`Error::NotOurs`], touching nothing, when
    /// `target` exists and is not provably jetflex's (see [`may_replace_dir`]). Creates
    /// `target`'s parent directories if needed and removes stale stagings of dead runs into
    /// `target`.
    pub fn new(target: &Path, command: &str) -> Result<Self> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| Error::Io {
                path: target.to_path_buf(),
                action: "output path has no directory name (give e.g. --out out/run1)",
                source: std::io::Error::from(std::io::ErrorKind::InvalidInput),
            })?;
        may_replace_dir(target)?;
        let parent = parent_of(target);
        // The parents this creates, deepest first: removed again (if still empty) when the run
        // fails, so that a failed run leaves nothing behind.
        let created: Vec<PathBuf> = parent
            .ancestors()
            .take_while(|p| !p.as_os_str().is_empty() && !p.exists())
            .map(Path::to_path_buf)
            .collect();
        std::fs::create_dir_all(parent).map_err(io(parent, "cannot create output directory"))?;
        clean_stale(parent, &name);
        let staging = parent.join(format!(
            ".{name}.partial-{}-{}",
            std::process::id(),
            next_seq()
        ));
        std::fs::create_dir(&staging).map_err(io(target, "cannot create output directory"))?;
        let stage = Self {
            target: target.to_path_buf(),
            staging,
            command: command.to_string(),
            created,
            committed: false,
        };
        // Marked at once, so that a crash leftover is recognisably jetflex's.
        Marker::new(command).write(&stage.staging)?;
        Ok(stage)
    }

    /// Where files are written until commit.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final directory.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Lists everything staged in the marker and moves the staged directory into place,
    /// replacing an existing one only if it is still provably jetflex's.
    pub fn commit(mut self) -> Result<PathBuf> {
        let mut marker = Marker::new(&self.command);
        for (path, e) in walk(&self.staging).map_err(io(&self.staging, "cannot read staging"))? {
            match e {
                Entry::File(len) => {
                    marker.files.insert(path, len);
                }
                Entry::Dir => marker.dirs.push(path),
                Entry::Other => {}
            }
        }
        marker.write(&self.staging)?;
        may_replace_dir(&self.target)?;
        let old = self.staging.with_file_name(format!(
            ".{}.old-{}-{}",
            self.target
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            std::process::id(),
            next_seq()
        ));
        let had_old = match std::fs::rename(&self.target, &old) {
            Ok(()) => true,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => false,
            Err(e) => return Err(io(&self.target, "cannot replace existing output directory")(e)),
        };
        if let Err(e) = std::fs::rename(&self.staging, &self.target) {
            if had_old {
                let _ = std::fs::rename(&old, &self.target);
            }
            return Err(io(&self.target, "cannot move output directory into place")(
                e,
            ));
        }
        self.committed = true;
        if had_old {
            let _ = std::fs::remove_dir_all(&old);
        }
        Ok(self.target.clone())
    }
}

impl Drop for StagedDir {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_dir_all(&self.staging);
            for dir in &self.created {
                // Only while empty: another run may have put something there meanwhile.
                let _ = std::fs::remove_dir(dir);
            }
        }
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn shards_making_one_parent_at_the_same_instant_all_get_in_and_none_loses_its_entry() {
        // As `design gait --shard` does for each of an array's tasks: the parent (absent, or
        // half-made by another), its `shards/`, then the shard's own fresh directory, each
        // recorded in the parent's marker. Eight at once, twenty times over.
        for round in 0..20 {
            let tmp = tempfile::tempdir().unwrap();
            let parent = tmp.path().join("out");
            let barrier = std::sync::Barrier::new(8);
            std::thread::scope(|s| {
                for k in 0..8 {
                    let (parent, barrier) = (&parent, &barrier);
                    s.spawn(move || {
                        barrier.wait();
                        marked_dir(parent, "jetflex design gait --shard")
                            .unwrap_or_else(|e| panic!("round {round}, shard {k}: {e}"));
                        let shards = parent.join("shards");
                        std::fs::create_dir_all(&shards).unwrap();
                        record_dir_in(parent, "shards").unwrap();
                        let mine = shards.join(format!("{k}-of-8"));
                        fresh_dir(&mine, "jetflex design gait --shard").unwrap();
                        record_dir_in(parent, &format!("shards/{k}-of-8")).unwrap();
                    });
                }
            });
            let marker = Marker::read(&parent).unwrap();
            for k in 0..8 {
                let name = format!("shards/{k}-of-8");
                assert!(
                    marker.dirs.contains(&name),
                    "round {round}: {name} lost: {:?}",
                    marker.dirs
                );
            }
        }
    }

    #[test]
    fn a_users_directory_is_still_refused_as_a_shards_parent() {
        let tmp = tempfile::tempdir().unwrap();
        let mine = tmp.path().join("mine");
        std::fs::create_dir_all(mine.join("shards/notes")).unwrap();
        std::fs::write(mine.join("shards/notes/todo.txt"), "mine").unwrap();
        assert!(marked_dir(&mine, "jetflex design gait --shard").is_err());
        std::fs::write(mine.join(".x.tmp-1-1"), "").unwrap();
        std::fs::remove_dir_all(mine.join("shards")).unwrap();
        std::fs::write(mine.join("paper.tex"), "mine").unwrap();
        assert!(marked_dir(&mine, "jetflex design gait --shard").is_err());
        assert_eq!(
            std::fs::read_to_string(mine.join("paper.tex")).unwrap(),
            "mine"
        );
    }

    use super::*;

    fn count(dir: &Path) -> usize {
        std::fs::read_dir(dir).unwrap().count()
    }

    #[test]
    fn uncommitted_stage_leaves_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        {
            let s = StagedDir::new(&target, "test").unwrap();
            std::fs::write(s.path().join("a.txt"), b"x").unwrap();
        }
        assert!(!target.exists());
        assert_eq!(count(tmp.path()), 0, "staging removed");
    }

    #[test]
    fn a_failed_run_removes_the_parents_it_created() {
        let tmp = tempfile::tempdir().unwrap();
        drop(StagedDir::new(&tmp.path().join("out/a/run"), "t").unwrap());
        assert_eq!(count(tmp.path()), 0, "out/a removed again");
        std::fs::create_dir(tmp.path().join("out")).unwrap();
        drop(StagedDir::new(&tmp.path().join("out/run"), "t").unwrap());
        assert!(
            tmp.path().join("out").exists(),
            "a parent that existed is kept"
        );
    }

    #[test]
    fn commit_replaces_an_older_run_of_its_own() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        let s = StagedDir::new(&target, "first").unwrap();
        std::fs::create_dir(s.path().join("frames")).unwrap();
        write_atomic(&s.path().join("frames/old.txt"), b"old").unwrap();
        s.commit().unwrap();
        let m = Marker::read(&target).unwrap();
        assert_eq!(m.files.get("frames/old.txt"), Some(&3));
        assert_eq!(m.dirs, ["frames"]);
        assert_eq!(m.command, "first");

        let s = StagedDir::new(&target, "second").unwrap();
        write_atomic(&s.path().join("new.txt"), b"new").unwrap();
        s.commit().unwrap();
        assert!(target.join("new.txt").exists());
        assert!(!target.join("frames").exists());
        assert_eq!(count(tmp.path()), 1, "no staging or old directory left");
    }

    #[test]
    fn an_empty_directory_may_be_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        std::fs::create_dir(&target).unwrap();
        let s = StagedDir::new(&target, "t").unwrap();
        s.commit().unwrap();
        assert!(target.join(MARKER).exists());
    }

    #[test]
    fn a_directory_without_marker_is_refused_and_kept() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("precious");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("thesis.tex"), b"my thesis").unwrap();
        let e = StagedDir::new(&target, "t").unwrap_err();
        assert!(matches!(e, Error::NotOurs { .. }), "{e}");
        assert!(e.is_bad_input());
        assert_eq!(
            std::fs::read(target.join("thesis.tex")).unwrap(),
            b"my thesis"
        );
        assert_eq!(count(tmp.path()), 1, "no staging made");
    }

    #[test]
    fn a_file_added_or_changed_in_a_run_directory_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("run");
        let s = StagedDir::new(&target, "t").unwrap();
        write_atomic(&s.path().join("summary.json"), b"{}").unwrap();
        s.commit().unwrap();
        assert!(may_replace_dir(&target).is_ok());

        std::fs::write(target.join("notes.txt"), b"mine").unwrap();
        let e = may_replace_dir(&target).unwrap_err().to_string();
        assert!(e.contains("notes.txt"), "{e}");
        std::fs::remove_file(target.join("notes.txt")).unwrap();

        std::fs::write(target.join("summary.json"), b"{\"edited\": 1}").unwrap();
        let e = may_replace_dir(&target).unwrap_err().to_string();
        assert!(e.contains("summary.json"), "{e}");

        // A forged marker of another tool does not count.
        std::fs::write(target.join(MARKER), b"{\"tool\": \"other\"}").unwrap();
        assert!(may_replace_dir(&target).is_err());
    }

    #[test]
    fn a_regular_file_is_refused_as_a_directory() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("afile");
        std::fs::write(&target, b"data").unwrap();
        let e = StagedDir::new(&target, "t").unwrap_err().to_string();
        assert!(e.contains("not a directory"), "{e}");
        assert_eq!(std::fs::read(&target).unwrap(), b"data");
    }

    #[test]
    fn files_in_a_directory_are_replaced_only_when_listed() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("run");
        let s = StagedDir::new(&dir, "t").unwrap();
        s.commit().unwrap();
        assert!(may_replace_in(&dir, &["a.png"]).is_ok(), "absent");
        std::fs::write(dir.join("a.png"), b"png").unwrap();
        assert!(may_replace_in(&dir, &["a.png"]).is_err(), "not recorded");
        record_in(&dir, &["a.png"]).unwrap();
        assert!(may_replace_in(&dir, &["a.png"]).is_ok(), "recorded");
        assert!(
            may_replace_dir(&dir).is_ok(),
            "the recorded file is jetflex's"
        );
    }

    #[test]
    fn stale_stagings_of_dead_processes_are_cleaned_and_live_ones_kept() {
        let tmp = tempfile::tempdir().unwrap();
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let live = std::process::id(); // our own: skipped
        let dead_marked = tmp.path().join(format!(".run.partial-{dead}-0"));
        let dead_unmarked = tmp.path().join(format!(".run.partial-{dead}-1"));
        let own = tmp.path().join(format!(".run.partial-{live}-99"));
        for d in [&dead_marked, &dead_unmarked, &own] {
            std::fs::create_dir(d).unwrap();
        }
        Marker::new("t").write(&dead_marked).unwrap();
        Marker::new("t").write(&own).unwrap();
        assert_eq!(clean_stale(tmp.path(), "run"), 1);
        assert!(!dead_marked.exists());
        assert!(dead_unmarked.exists(), "no marker: not provably jetflex's");
        assert!(own.exists());

        // Died between the renames: the old output is restored, not deleted.
        let old = tmp.path().join(format!(".out.old-{dead}-2"));
        std::fs::create_dir(&old).unwrap();
        Marker::new("t").write(&old).unwrap();
        std::fs::write(old.join("summary.json"), "{}").unwrap();
        assert_eq!(clean_stale(tmp.path(), "out"), 1);
        assert!(tmp.path().join("out/summary.json").exists());
    }
}
