//! Mesa's drivers (through libwayland's display probe) print "error: XDG_RUNTIME_DIR is invalid
//! or not set in the environment." on headless machines (CI, servers, root shells) when the
//! first graphics adapter is opened, although nothing is wrong. Before jetflex opens its first
//! adapter, an unset `XDG_RUNTIME_DIR` is pointed at a private directory, so the only `error:`
//! lines in a user's log (their CI's, a program using the library) are real ones.

use std::sync::Once;

/// Points an unset `XDG_RUNTIME_DIR` at a private directory, once per process.
pub(crate) fn ensure() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
            return;
        }
        let dir = std::env::temp_dir().join(format!("jetflex-runtime-{}", std::process::id()));
        if std::fs::create_dir_all(&dir).is_err() {
            return;
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        // SAFETY: runs once, before jetflex first opens a graphics adapter, so no driver thread
        // of jetflex's reads the environment yet; Rust's own environment access is locked. A
        // program that reads the environment from C threads of its own while creating its first
        // `Renderer` should set XDG_RUNTIME_DIR itself beforehand (then this does nothing).
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    });
}
