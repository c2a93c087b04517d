//! Unitree's CRC32 of the low-level messages.
//!
//! The SDK packs a message into its 4-byte-aligned C layout (`LowCmd_`: 1 004 bytes, `LowState_`:
//! 2 092 bytes, the formats of unitree_sdk2_python's `utils/crc.py`), reads it as little-endian
//! 32-bit words and runs `crc32_core` over every word but the last (the `crc` field itself):
//! polynomial 0x04C11DB7, initial value 0xFFFFFFFF, most significant bit first, no reflection, no
//! final xor, and the data bit XORed into the polynomial step as the SDK does. That equals
//! CRC-32/MPEG-2 over each word's bytes, most significant byte first (the test checks it against
//! that catalogue's check value). The robot drops a command whose `crc` does not match.

use crate::msg::{LowCmd, LowState};

/// Size of a packed `LowCmd_` (bytes).
pub const LOW_CMD_PACKED_BYTES: usize = 1004;
/// Size of a packed `LowState_` (bytes).
pub const LOW_STATE_PACKED_BYTES: usize = 2092;

/// The SDK's `crc32_core` over `words`.
pub fn crc32_core(words: &[u32]) -> u32 {
    const POLY: u32 = 0x04C1_1DB7;
    let mut crc: u32 = 0xFFFF_FFFF;
    for &data in words {
        let mut bit = 1u32 << 31;
        for _ in 0..32 {
            crc = if crc & 0x8000_0000 != 0 { (crc << 1) ^ POLY } else { crc << 1 };
            if data & bit != 0 {
                crc ^= POLY;
            }
            bit >>= 1;
        }
    }
    crc
}

/// Appends little-endian values with the C layout's padding.
#[derive(Default)]
struct Packer(Vec<u8>);

impl Packer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn pad(&mut self, n: usize) {
        self.0.extend(std::iter::repeat_n(0, n));
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn i16(&mut self, v: i16) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn words(&self) -> Vec<u32> {
        self.0.chunks_exact(4).map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
    }
}

/// A `LowCmd_` in the SDK's packed layout (`<2B2x` + `B3x5fI`×35 + `5I`).
pub fn pack_low_cmd(m: &LowCmd) -> Vec<u8> {
    let mut p = Packer::default();
    p.u8(m.mode_pr);
    p.u8(m.mode_machine);
    p.pad(2);
    for c in &m.motor_cmd {
        p.u8(c.mode);
        p.pad(3);
        for v in [c.q, c.dq, c.tau, c.kp, c.kd] {
            p.f32(v);
        }
        p.u32(c.reserve);
    }
    m.reserve.iter().for_each(|&r| p.u32(r));
    p.u32(m.crc);
    p.0
}

/// A `LowState_` in the SDK's packed layout (`<2I2B2xI` + `13fh2x` + `B3x4f2hf7I`×35 + `40B5I`).
pub fn pack_low_state(m: &LowState) -> Vec<u8> {
    let mut p = Packer::default();
    m.version.iter().for_each(|&v| p.u32(v));
    p.u8(m.mode_pr);
    p.u8(m.mode_machine);
    p.pad(2);
    p.u32(m.tick);
    let imu = &m.imu_state;
    imu.quaternion
        .iter()
        .chain(&imu.gyroscope)
        .chain(&imu.accelerometer)
        .chain(&imu.rpy)
        .for_each(|&v| p.f32(v));
    p.i16(imu.temperature);
    p.pad(2);
    for s in &m.motor_state {
        p.u8(s.mode);
        p.pad(3);
        for v in [s.q, s.dq, s.ddq, s.tau_est] {
            p.f32(v);
        }
        s.temperature.iter().for_each(|&t| p.i16(t));
        p.f32(s.vol);
        s.sensor.iter().chain([&s.motorstate]).chain(&s.reserve).for_each(|&w| p.u32(w));
    }
    m.wireless_remote.iter().for_each(|&b| p.u8(b));
    m.reserve.iter().for_each(|&r| p.u32(r));
    p.u32(m.crc);
    p.0
}

/// The CRC over every packed word but the last.
fn crc_of_packed(p: &[u8]) -> u32 {
    let words = Packer(p.to_vec()).words();
    crc32_core(&words[..words.len() - 1])
}

/// The `crc` a `LowCmd_` must carry.
pub fn low_cmd_crc(m: &LowCmd) -> u32 {
    crc_of_packed(&pack_low_cmd(m))
}

/// The `crc` a `LowState_` carries.
pub fn low_state_crc(m: &LowState) -> u32 {
    crc_of_packed(&pack_low_state(m))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// CRC-32/MPEG-2, byte-wise, most significant bit first (the catalogue's definition).
    fn mpeg2(bytes: &[u8]) -> u32 {
        let mut crc: u32 = 0xFFFF_FFFF;
        for &b in bytes {
            crc ^= (b as u32) << 24;
            for _ in 0..8 {
                crc = if crc & 0x8000_0000 != 0 { (crc << 1) ^ 0x04C1_1DB7 } else { crc << 1 };
            }
        }
        crc
    }

    #[test]
    fn the_packed_layouts_have_the_sdk_sizes() {
        assert_eq!(pack_low_cmd(&LowCmd::default()).len(), LOW_CMD_PACKED_BYTES);
        assert_eq!(pack_low_state(&LowState::default()).len(), LOW_STATE_PACKED_BYTES);
    }

    /// The word CRC is CRC-32/MPEG-2 over each word's big-endian bytes, whose catalogue check
    /// value is 0x0376E6E7 for "123456789".
    #[test]
    fn the_word_crc_is_mpeg2_over_big_endian_words() {
        assert_eq!(mpeg2(b"123456789"), 0x0376_E6E7);
        let words = [0x0102_0304u32, 0xDEAD_BEEF, 0, 0xFFFF_FFFF, 0x8000_0001];
        let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_be_bytes()).collect();
        assert_eq!(crc32_core(&words), mpeg2(&bytes));
    }

    /// The field offsets of the packed command, spot-checked: a value written into a field
    /// shows up at the byte offset of the C layout.
    #[test]
    fn fields_land_at_the_c_layout_offsets() {
        let mut m = LowCmd { mode_pr: 1, mode_machine: 5, ..LowCmd::default() };
        m.motor_cmd[1].q = 1.5;
        m.motor_cmd[34].kd = 2.0;
        m.crc = 0xAABB_CCDD;
        let p = pack_low_cmd(&m);
        assert_eq!((p[0], p[1]), (1, 5));
        // Slot k starts at 4 + 28k; q is 4 bytes into it.
        assert_eq!(&p[4 + 28 + 4..4 + 28 + 8], &1.5f32.to_le_bytes());
        assert_eq!(&p[4 + 28 * 34 + 20..4 + 28 * 34 + 24], &2.0f32.to_le_bytes());
        assert_eq!(&p[1000..1004], &0xAABB_CCDDu32.to_le_bytes());
    }

    /// The CRC covers every field but itself: changing any field changes it, changing the crc
    /// field does not.
    #[test]
    fn the_crc_covers_every_field_but_itself() {
        let base = LowCmd::default();
        let c0 = low_cmd_crc(&base);
        let mut m = base.clone();
        m.crc = 12345;
        assert_eq!(low_cmd_crc(&m), c0);
        let mut m = base.clone();
        m.reserve[3] = 1;
        assert_ne!(low_cmd_crc(&m), c0);
        let mut m = base.clone();
        m.motor_cmd[17].tau = 0.5;
        assert_ne!(low_cmd_crc(&m), c0);
        let mut s = LowState::default();
        let s0 = low_state_crc(&s);
        s.wireless_remote[39] = 1;
        assert_ne!(low_state_crc(&s), s0);
    }
}
