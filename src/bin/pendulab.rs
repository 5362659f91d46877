//! The `pendulab` command-line tool; all the work is in [`pendulab::cli`].

use std::io::Write;
use std::process::ExitCode;

fn main() -> ExitCode {
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match pendulab::cli::run_from_args(std::env::args_os(), &mut out) {
        Err(clap_error) => {
            // Help and version go to stdout with success; usage errors to stderr.
            let _ = clap_error.print();
            if clap_error.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            }
        }
        Ok(Ok(())) => {
            let _ = out.flush();
            ExitCode::SUCCESS
        }
        Ok(Err(pendulab::cli::CliError::Output(e)))
            if e.kind() == std::io::ErrorKind::BrokenPipe =>
        {
            ExitCode::SUCCESS
        }
        Ok(Err(error)) => {
            let _ = writeln!(std::io::stderr(), "error: {error}");
            ExitCode::FAILURE
        }
    }
}
