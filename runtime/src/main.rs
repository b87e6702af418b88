//! The `bentaxis` command line ([`bentaxis::cli`]).

fn main() -> std::process::ExitCode {
    bentaxis::cli::main()
}
