//! The controller's and the robot's endpoints find each other on the loopback interface and
//! carry a command, a state and a localization message intact, CRC included.

mod common;

use physhsi_robot::{
    ControllerEndpoint, DdsConfig, LocalizationMsg, LowState, ObjectPose, RobotEndpoint, low_cmd_crc,
    low_state_crc,
};
use std::time::{Duration, Instant};

/// The domain these tests use (not the robot's 0, so a G1 on the network is never addressed).
const TEST_DOMAIN: i32 = 42;

fn receive<T>(mut poll: impl FnMut() -> Option<T>, resend: impl Fn()) -> T {
    let start = Instant::now();
    loop {
        resend();
        if let Some(m) = poll() {
            return m;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "nothing received in 10 s");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn command_and_state_cross_loopback_intact() {
    if physhsi_robot::isolation::rerun_isolated("command_and_state_cross_loopback_intact") {
        return;
    }
    let cfg = DdsConfig { domain_id: TEST_DOMAIN, interface: Some("lo".into()) };
    let robot = RobotEndpoint::open(&cfg).unwrap();
    let controller = ControllerEndpoint::open(&cfg).unwrap();
    controller.wait_for_robot(Duration::from_secs(10)).unwrap();
    robot.wait_for_controller(Duration::from_secs(10)).unwrap();

    let cmd = common::test_command();
    let got = receive(|| robot.take_command(), || controller.send_command(cmd.clone()).unwrap());
    assert_eq!(got, cmd);
    assert_eq!(low_cmd_crc(&got), got.crc);

    let mut state = LowState { tick: 123_456, mode_machine: 5, ..LowState::default() };
    state.imu_state.quaternion = [1.0, 0.0, 0.0, 0.0];
    state.motor_state[3].q = 0.3;
    state.motor_state[28].dq = -1.5;
    state.wireless_remote[2] = 7;
    state.crc = low_state_crc(&state);
    let got = receive(|| controller.take_state(), || robot.send_state(state.clone()).unwrap());
    assert_eq!(got, state);

    let loc = LocalizationMsg {
        stamp_ms: 7,
        pelvis_position: [0.1, 0.2, 0.75],
        pelvis_quaternion: [1.0, 0.0, 0.0, 0.0],
        objects: vec![ObjectPose {
            name: "chair".into(),
            position: [1.0, 0.0, 0.25],
            quaternion: [0.0, 0.0, 0.0, 1.0],
            half_extents: [0.2, 0.2, 0.25],
            estimate: "fine".into(),
        }],
    };
    let got = receive(|| controller.take_localization(), || robot.send_localization(loc.clone()).unwrap());
    assert_eq!(got, loc);
}
