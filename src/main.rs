//! The `physhsi` binary: links every built-in task crate and runs the CLI of `physhsi-core`.

fn main() -> std::process::ExitCode {
    physhsi_core::cli::run()
}
