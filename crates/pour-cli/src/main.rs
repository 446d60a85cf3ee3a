//! The `pour` command.

fn main() -> std::process::ExitCode {
    pour_cli::main_with_args(std::env::args_os())
}
