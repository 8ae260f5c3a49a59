fn main() -> std::process::ExitCode {
    traco::cli::main()
}
