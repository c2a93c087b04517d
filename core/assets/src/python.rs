//! The same skip-or-fail rule for tests that run an outside Python package (CycloneDDS, ONNX
//! Runtime) as for the shared data: absent, the test prints a notice and skips, unless its
//! `PHYSHSI_REQUIRE_…=1` variable says CI installed the package, in which case it fails.

use std::process::{Command, Stdio};

/// Whether `python3 -c "import <module>"` works. When it does not: a panic naming the
/// `require_env` variable if that is `1`, otherwise a notice that `test` is skipped, and `false`.
pub fn python_module_for_test(test: &str, module: &str, require_env: &str) -> bool {
    let required = std::env::var(require_env).as_deref() == Ok("1");
    skip_or_fail(python_imports(module), test, module, require_env, required)
}

fn python_imports(module: &str) -> bool {
    Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn skip_or_fail(found: bool, test: &str, module: &str, require_env: &str, required: bool) -> bool {
    if !found {
        assert!(
            !required,
            "{test}: {require_env}=1 but python3 cannot import {module} (pip install {module})"
        );
        eprintln!("NOTICE: skipping {test}: python3 has no `{module}` package");
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_module_is_a_skip_unless_required() {
        assert!(!python_imports("physhsi_no_such_module_xyz"));
        assert!(!skip_or_fail(false, "t", "m", "PHYSHSI_REQUIRE_M", false));
        assert!(skip_or_fail(true, "t", "m", "PHYSHSI_REQUIRE_M", true));
        let failed = std::panic::catch_unwind(|| skip_or_fail(false, "t", "m", "PHYSHSI_REQUIRE_M", true));
        let message = *failed.unwrap_err().downcast::<String>().unwrap();
        assert!(message.contains("t: PHYSHSI_REQUIRE_M=1 but python3 cannot import m"), "{message}");
        if Command::new("python3").arg("--version").status().is_ok_and(|s| s.success()) {
            assert!(python_imports("json"), "python3 imports its standard library");
        }
    }
}
