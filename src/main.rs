fn main() -> std::process::ExitCode {
    servopt::cli::main()
}
