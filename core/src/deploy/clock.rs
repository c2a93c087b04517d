//! The runtime's time: a monotonic wall clock on the robot, a stepped one in tests.

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A clock the control loop waits on.
pub trait Clock: Send + Sync {
    /// Time since the clock started.
    fn now(&self) -> Duration;
    /// Waits until `now() ≥ t` (returns at once when it already is).
    fn sleep_until(&self, t: Duration);
}

/// The monotonic wall clock (`std::time::Instant`). Sleeps to 1 ms before the deadline and
/// spins the rest, so ticks start within microseconds of it.
#[derive(Debug)]
pub struct MonotonicClock {
    start: Instant,
}

impl MonotonicClock {
    /// A clock that starts now.
    pub fn new() -> Self {
        Self { start: Instant::now() }
    }
}

impl Default for MonotonicClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MonotonicClock {
    fn now(&self) -> Duration {
        self.start.elapsed()
    }

    fn sleep_until(&self, t: Duration) {
        const SPIN: Duration = Duration::from_millis(1);
        loop {
            let now = self.now();
            if now >= t {
                return;
            }
            let left = t - now;
            if left > SPIN {
                std::thread::sleep(left - SPIN);
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

/// A clock that jumps to every deadline at once: a lock-step simulated robot and the control
/// loop then run as fast as the computer allows, with the same timestamps as in real time.
#[derive(Debug, Default)]
pub struct SteppedClock {
    now: Mutex<Duration>,
}

impl SteppedClock {
    /// Moves the clock forward by `dt` (a test's way to let time pass without a tick).
    pub fn advance(&self, dt: Duration) {
        if let Ok(mut now) = self.now.lock() {
            *now += dt;
        }
    }
}

impl Clock for SteppedClock {
    fn now(&self) -> Duration {
        self.now.lock().map(|n| *n).unwrap_or_default()
    }

    fn sleep_until(&self, t: Duration) {
        if let Ok(mut now) = self.now.lock() {
            *now = (*now).max(t);
        }
    }
}
