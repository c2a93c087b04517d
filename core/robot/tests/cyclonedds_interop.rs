//! Interoperability with CycloneDDS, the DDS the Unitree SDK runs on: an independent CycloneDDS
//! participant (`tools/dds/cyclone_peer.py`, the `cyclonedds` Python package) plays the robot
//! on the loopback interface of a private network namespace ([`physhsi_robot::isolation`]). It publishes `LowState_`, whose CRC we check with ours, and
//! receives our `LowCmd_`, whose CRC it checks with its own implementation.
//!
//! Skipped with a notice when `python3 -c "import cyclonedds"` fails, unless
//! `PHYSHSI_REQUIRE_CYCLONEDDS=1` (which `.ci/run` sets after installing the package).

mod common;

use physhsi_robot::{ControllerEndpoint, DdsConfig, low_state_crc};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const TEST_DOMAIN: i32 = 43;

fn peer_script() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tools/dds/cyclone_peer.py")
}

#[test]
fn a_cyclonedds_robot_reads_our_commands_and_we_read_its_state() {
    if physhsi_robot::isolation::rerun_isolated("a_cyclonedds_robot_reads_our_commands_and_we_read_its_state")
    {
        return;
    }
    if !physhsi_assets::python_module_for_test(
        "the CycloneDDS interoperability test",
        "cyclonedds",
        "PHYSHSI_REQUIRE_CYCLONEDDS",
    ) {
        return;
    }
    let mut peer = Command::new("python3")
        .arg(peer_script())
        .args(["--domain", &TEST_DOMAIN.to_string(), "--seconds", "30", "--need", "20"])
        .stdout(Stdio::piped())
        .spawn()
        .expect("starting the CycloneDDS peer");
    let controller =
        ControllerEndpoint::open(&DdsConfig { domain_id: TEST_DOMAIN, interface: Some("lo".into()) })
            .unwrap();
    let cmd = common::test_command();
    let (mut states, mut crc_ok) = (0, 0);
    let start = Instant::now();
    let status = loop {
        controller.send_command(cmd.clone()).unwrap();
        if let Some(s) = controller.take_state() {
            states += 1;
            if low_state_crc(&s) == s.crc && s.mode_machine == 5 && (s.motor_state[3].q - 0.06).abs() < 1e-6 {
                crc_ok += 1;
            }
        }
        if let Some(status) = peer.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > Duration::from_secs(40) {
            let _ = peer.kill();
            panic!("the CycloneDDS peer did not finish in 40 s");
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let mut report = String::new();
    std::io::Read::read_to_string(peer.stdout.as_mut().unwrap(), &mut report).unwrap();
    assert!(status.success(), "the CycloneDDS peer reports: {report}");
    assert!(
        states > 0 && crc_ok == states,
        "{crc_ok} of {states} LowState_ from CycloneDDS passed our CRC check"
    );
}
