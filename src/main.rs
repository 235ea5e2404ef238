//! The `jetflex` binary: parse arguments, call the library, print the error chain on one line,
//! exit 0 (ok), 2 (bad input: scene or arguments) or 1 (anything else).

use clap::Parser as _;

fn main() -> std::process::ExitCode {
    let cli = jetflex::cli::Cli::parse();
    match jetflex::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            let bad_input = e.chain().any(|c| c.downcast_ref::<jetflex::Error>().is_some_and(jetflex::Error::is_bad_input));
            std::process::ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
