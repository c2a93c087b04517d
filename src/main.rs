//! The `physhsi` binary: links every built-in task crate and runs the CLI of `physhsi-core`.
//!
//! Rust links a dependency only when code names it, and a task registers itself (through
//! `inventory`) only when it is linked, so each built-in task crate is named here.

use physhsi_task_carry_box as _;
use physhsi_task_lie_down as _;
use physhsi_task_sit_down as _;
use physhsi_task_stand_up as _;
use physhsi_task_stylized_loco as _;

fn main() -> std::process::ExitCode {
    physhsi_core::cli::run()
}
