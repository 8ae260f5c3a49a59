//! The `traco` command line.

mod cli;

fn main() -> std::process::ExitCode {
    traco::outputs::remove_temporaries_on_signals();
    cli::main()
}
