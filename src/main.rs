//! The `jetflex` binary: parse arguments, call the library, print the error chain on one line,
//! exit 0 (ok), 2 (bad input: scene, arguments, an output path jetflex did not write), 130/143
//! (stopped by SIGINT/SIGTERM) or 1 (anything else).

use clap::Parser as _;

fn main() -> std::process::ExitCode {
    if let Err(e) = jetflex::interrupt::install() {
        eprintln!("error: {e}");
        return std::process::ExitCode::from(1);
    }
    let cli = match jetflex::cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line: clap's message without its usage hint.
            // A message that ends in a colon ("the following required arguments were not
            // provided:") lists its arguments on the indented lines below: they join it.
            let text = e.render().to_string();
            let mut lines = text.lines().skip_while(|l| l.trim().is_empty());
            let mut line = lines.next().unwrap_or("invalid arguments").to_string();
            if line.ends_with(':') {
                let items: Vec<&str> = lines
                    .take_while(|l| l.starts_with(char::is_whitespace) && !l.trim().is_empty())
                    .map(str::trim)
                    .collect();
                line = format!("{line} {}", items.join(", "));
            }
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
            eprintln!("error: {}", elide_long_words(&one_line_chain(&e)));
            if let Some(signal) = e
                .chain()
                .find_map(|c| c.downcast_ref::<jetflex::Error>())
                .and_then(jetflex::Error::signal)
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

/// The message with every word longer than 120 characters (a pasted value, a 100 kB string from
/// a broken scene) cut to its first 60 and last 20 characters, so that the error stays a line a
/// person can read.
fn elide_long_words(message: &str) -> String {
    message
        .split(' ')
        .map(|w| {
            let n = w.chars().count();
            if n <= 120 {
                return w.to_string();
            }
            let head: String = w.chars().take(60).collect();
            let tail: String = w.chars().skip(n - 20).collect();
            format!("{head}…({} characters)…{tail}", n - 80)
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The error and its causes on one line, `: `-separated, each cause once: a cause whose text
/// already ends the message (an I/O error that names its OS error itself) is not repeated.
fn one_line_chain(e: &anyhow::Error) -> String {
    let mut out = e.to_string();
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if !out.ends_with(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
    }
    out
}
