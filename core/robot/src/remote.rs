//! The wireless remote's buttons in `LowState_::wireless_remote`: bytes 2–3 are a 16-bit key
//! field, byte 2 bit 0 R1, 1 L1, 2 start, 3 select, 4 R2, 5 L2, 6 F1, 7 F2, byte 3 bit 0 A, 1 B,
//! 2 X, 3 Y, 4 up, 5 right, 6 down, 7 left (the layout of the Unitree SDK's joystick helpers).

/// Byte 2 bit of "start".
const START_BIT: u8 = 1 << 2;
/// Byte 2 bit of "select".
const SELECT_BIT: u8 = 1 << 3;

/// Whether "start" is pressed.
pub fn start_pressed(remote: &[u8; 40]) -> bool {
    remote[2] & START_BIT != 0
}

/// Whether "select" is pressed.
pub fn select_pressed(remote: &[u8; 40]) -> bool {
    remote[2] & SELECT_BIT != 0
}

/// Sets "start" and "select" in a remote's bytes.
pub fn set_buttons(remote: &mut [u8; 40], start: bool, select: bool) {
    remote[2] &= !(START_BIT | SELECT_BIT);
    if start {
        remote[2] |= START_BIT;
    }
    if select {
        remote[2] |= SELECT_BIT;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buttons_round_trip_without_touching_the_others() {
        let mut r = [0u8; 40];
        r[2] = 0b0000_0001; // R1 held
        set_buttons(&mut r, true, false);
        assert!(start_pressed(&r) && !select_pressed(&r));
        assert_eq!(r[2], 0b0000_0101);
        set_buttons(&mut r, false, true);
        assert!(!start_pressed(&r) && select_pressed(&r));
        assert_eq!(r[2], 0b0000_1001);
    }
}
