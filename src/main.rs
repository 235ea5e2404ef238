//! The `jetflex` binary: parse arguments, call the library, print the error chain on one line,
//! exit 0 (ok), 2 (bad input: scene, arguments, an output path jetflex did not write), 130/143
//! (stopped by SIGINT/SIGTERM) or 1 (anything else).

use clap::Parser as _;

fn main() -> std::process::ExitCode {
    quiet_vulkan_loader();
    if let Err(e) = jetflex::interrupt::install() {
        eprintln!("error: {e}");
        return std::process::ExitCode::from(1);
    }
    let cli = match jetflex::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line: clap's message without its usage hint.
            let text = e.render().to_string();
            let line = text
                .lines()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("invalid arguments");
            eprintln!(
                "error: {} (see jetflex --help)",
                line.trim_start_matches("error: ")
            );
            return std::process::ExitCode::from(2);
        }
    };
    match jetflex::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if let Some(&jetflex::Error::Interrupted { signal }) =
                e.chain().find_map(|c| c.downcast_ref::<jetflex::Error>())
            {
                return std::process::ExitCode::from(jetflex::interrupt::exit_status(signal));
            }
            let bad_input = e.chain().any(|c| {
                c.downcast_ref::<jetflex::Error>()
                    .is_some_and(jetflex::Error::is_bad_input)
            });
            std::process::ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" on headless
/// machines (CI, servers, root shells) although nothing is wrong. Point it at a private
/// directory when it is unset, so the only `error:` line a user sees is jetflex's own.
fn quiet_vulkan_loader() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let dir = std::env::temp_dir().join(format!("jetflex-runtime-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_ok() {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt as _;
            let _ = std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700));
        }
        // SAFETY: called first thing in main, before any thread exists, so nothing reads the
        // environment concurrently.
        unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
    }
}
