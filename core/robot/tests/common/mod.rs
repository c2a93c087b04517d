//! What the DDS tests of this crate share.

use physhsi_robot::{LowCmd, low_cmd_crc};

/// The command both DDS tests send (the CycloneDDS peer checks this content): motor k enabled
/// with q = 0.01 k, kp = 100 + k, kd = 2, `mode_machine` 5, the CRC set.
pub fn test_command() -> LowCmd {
    let mut cmd = LowCmd { mode_machine: 5, ..LowCmd::default() };
    for (k, m) in cmd.motor_cmd.iter_mut().enumerate().take(29) {
        m.mode = 1;
        m.q = 0.01 * k as f32;
        m.kp = 100.0 + k as f32;
        m.kd = 2.0;
    }
    cmd.crc = low_cmd_crc(&cmd);
    cmd
}
