//! A private network for DDS tests: the test re-runs itself inside a new user and network
//! namespace (`unshare -rn`) whose only interface is a loopback with multicast switched on, so
//! discovery traffic never leaves the process tree and no robot on a real network is reached.
//!
//! ```ignore
//! #[test]
//! fn talks_over_dds() {
//!     if physhsi_robot::isolation::rerun_isolated("talks_over_dds") { return; }
//!     // … the test proper, now inside the namespace …
//! }
//! ```

use std::process::Command;

/// Set in the re-run test's environment.
const INNER: &str = "PHYSHSI_DDS_NAMESPACE";

/// The shell commands that prepare the namespace's loopback for multicast discovery.
const PREPARE: &str = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo";

/// Whether this process already runs inside the private namespace.
pub fn inside() -> bool {
    std::env::var_os(INNER).is_some()
}

/// Outside the namespace: re-runs test `name` of the current test binary inside it, panics if
/// it fails there, and returns `true` (the caller returns). Inside: returns `false` (the
/// caller runs the test). Panics naming what is missing when the namespace cannot be made
/// (`unshare` and `ip` from util-linux and iproute2, unprivileged user namespaces).
pub fn rerun_isolated(name: &str) -> bool {
    if inside() {
        return false;
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let script = format!("{PREPARE} && exec \"$0\" --exact \"$1\" --nocapture --test-threads 1");
    let out = Command::new("unshare")
        .args(["-rn", "sh", "-c", &script])
        .arg(&exe)
        .arg(name)
        .env(INNER, "1")
        .output()
        .unwrap_or_else(|e| {
            panic!("running `unshare -rn` for an isolated DDS test: {e} (util-linux's unshare is needed)")
        });
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(
        out.status.success(),
        "test {name} inside a private network namespace failed ({}):\n{text}",
        out.status
    );
    assert!(text.contains("1 passed"), "test {name} did not run inside the namespace:\n{text}");
    eprint!("{text}");
    true
}
