//! Hot reload: the scene file is watched (notify: inotify on Linux), and a change to it asks the
//! simulation to reload. The file's directory is watched, not the file, because editors save by
//! writing a new file and renaming it over the old one; events for other files are ignored.

use std::path::{Path, PathBuf};

use notify::{EventKind, RecursiveMode, Watcher as _};

use crate::error::{Error, Result};

/// A watch on one scene file; dropped, it stops.
pub struct SceneWatch {
    _watcher: notify::RecommendedWatcher,
}

/// Calls `changed` whenever `path` is written, created or renamed into place.
pub fn watch(path: &Path, changed: impl Fn() + Send + 'static) -> Result<SceneWatch> {
    let file = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let dir = file
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let name = file.file_name().map(|n| n.to_os_string());
    let err = |e: notify::Error| Error::Io {
        path: dir.clone(),
        action: "cannot watch the scene's directory for changes",
        source: std::io::Error::other(e.to_string()),
    };
    let mut watcher = notify::recommended_watcher(move |res: notify::Result<notify::Event>| {
        let Ok(ev) = res else { return };
        let touches = ev.paths.iter().any(|p| p.file_name() == name.as_deref());
        let writes = matches!(
            ev.kind,
            EventKind::Modify(_) | EventKind::Create(_) | EventKind::Any
        );
        if touches && writes {
            changed();
        }
    })
    .map_err(err)?;
    watcher
        .watch(&dir, RecursiveMode::NonRecursive)
        .map_err(err)?;
    Ok(SceneWatch { _watcher: watcher })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::{Duration, Instant};

    #[test]
    fn a_save_is_seen_and_other_files_are_not() {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let scene = dir.path().join("s.toml");
        std::fs::write(&scene, "a").expect("write");
        let n = Arc::new(AtomicUsize::new(0));
        let seen = n.clone();
        let _w = watch(&scene, move || {
            seen.fetch_add(1, Ordering::SeqCst);
        })
        .expect("a watch");
        std::fs::write(dir.path().join("other.toml"), "b").expect("write");
        std::thread::sleep(Duration::from_millis(200));
        assert_eq!(n.load(Ordering::SeqCst), 0, "another file's change");
        // An editor's save: a new file renamed over the scene.
        std::fs::write(dir.path().join("s.toml.tmp"), "c").expect("write");
        std::fs::rename(dir.path().join("s.toml.tmp"), &scene).expect("rename");
        let t0 = Instant::now();
        while n.load(Ordering::SeqCst) == 0 && t0.elapsed() < Duration::from_secs(5) {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(n.load(Ordering::SeqCst) > 0, "the save was not seen");
    }
}
