//! Printing command results on stdout without `println!`'s panic when the reader has gone
//! (`physhsi list | head -1`): [`say!`](crate::say) returns the write error, which the CLI's
//! entry point recognizes (`io::ErrorKind::BrokenPipe`) and ends the command quietly with.

use std::io::Write;

/// Writes one line to stdout.
pub fn line(args: std::fmt::Arguments<'_>) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)?;
    out.write_all(b"\n")
}

/// `say!("…", args)`: one line on stdout like `println!`, `?`-propagating a write error from
/// the enclosing function (which must return a `Result` whose error converts from
/// `std::io::Error`).
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::stdout::line(format_args!($($arg)*))?
    };
}
