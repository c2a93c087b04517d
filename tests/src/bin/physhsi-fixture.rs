//! A third-party binary: names its own task crate and gets the whole `physhsi` CLI.

use physhsi_fixture_task as _;

fn main() -> std::process::ExitCode {
    physhsi_core::cli::run()
}
