//! Run-relative timestamps in nanoseconds and the step clock that maps control steps to them.
//!
//! Every message in a physhsi recording is stamped with the time since the start of the run
//! (simulation time, not wall-clock time): step 0 is at 0 ns. Foxglove shows such files as
//! starting at 1970-01-01 00:00:00 UTC, which keeps the time axis equal to the run's time.

use serde::{Deserialize, Serialize};

use crate::error::{Result, invalid};

const NANOS_PER_SEC: u64 = 1_000_000_000;

/// A point in run-relative time, in nanoseconds since the start of the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Time(u64);

impl Time {
    /// The start of the run.
    pub const ZERO: Time = Time(0);

    /// The time `nanos` nanoseconds after the start of the run.
    pub const fn from_nanos(nanos: u64) -> Self {
        Time(nanos)
    }

    /// Nanoseconds since the start of the run.
    pub const fn nanos(self) -> u64 {
        self.0
    }

    /// The time `secs` seconds after the start of the run, rounded to the nearest nanosecond.
    ///
    /// Fails for negative, non-finite or out-of-range (beyond ~584 years) values.
    pub fn from_secs_f64(secs: f64) -> Result<Self> {
        let nanos = secs * NANOS_PER_SEC as f64;
        if !secs.is_finite() || secs < 0.0 || nanos >= u64::MAX as f64 {
            return Err(invalid(
                "time in seconds",
                format!("got {secs}; expected a finite, non-negative number of seconds"),
            ));
        }
        Ok(Time(nanos.round() as u64))
    }

    /// Seconds since the start of the run.
    pub fn as_secs_f64(self) -> f64 {
        self.0 as f64 / NANOS_PER_SEC as f64
    }

    /// This time as a Foxglove timestamp (seconds saturate at `u32::MAX`, about 136 years).
    pub fn to_foxglove(self) -> foxglove::messages::Timestamp {
        let secs = u32::try_from(self.0 / NANOS_PER_SEC).unwrap_or(u32::MAX);
        let nanos = (self.0 % NANOS_PER_SEC) as u32;
        foxglove::messages::Timestamp::new(secs, nanos)
    }

    /// The time a Foxglove timestamp denotes.
    pub fn from_foxglove(stamp: &foxglove::messages::Timestamp) -> Self {
        Time(u64::from(stamp.sec()) * NANOS_PER_SEC + u64::from(stamp.nsec()))
    }
}

/// Maps step indices of a fixed-rate loop to run-relative times: step `k` is at `k · period`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StepClock {
    period_ns: u64,
}

impl StepClock {
    /// The 50 Hz policy loop (20 ms per step) of the paper and the release.
    pub const POLICY_50HZ: StepClock = StepClock { period_ns: 20_000_000 };
    /// The 200 Hz physics sub-step (5 ms, four per policy step).
    pub const PHYSICS_200HZ: StepClock = StepClock { period_ns: 5_000_000 };

    /// A clock with the given period in nanoseconds; fails for a zero period.
    pub fn from_period_nanos(period_ns: u64) -> Result<Self> {
        if period_ns == 0 {
            return Err(invalid("step clock period", "got 0 ns; expected a positive period"));
        }
        Ok(StepClock { period_ns })
    }

    /// A clock ticking at `hz`, its period rounded to the nearest nanosecond.
    ///
    /// Fails for non-finite, non-positive or absurd rates (above 1 GHz).
    pub fn from_hz(hz: f64) -> Result<Self> {
        if !hz.is_finite() || hz <= 0.0 || hz > NANOS_PER_SEC as f64 {
            return Err(invalid(
                "step clock rate",
                format!("got {hz} Hz; expected a finite rate in (0, 1e9] Hz"),
            ));
        }
        Self::from_period_nanos((NANOS_PER_SEC as f64 / hz).round() as u64)
    }

    /// The period of one step.
    pub fn period(self) -> Time {
        Time(self.period_ns)
    }

    /// The time of step `step` (saturating at the end of representable time).
    pub fn at(self, step: u64) -> Time {
        Time(step.saturating_mul(self.period_ns))
    }

    /// The index of the step in progress at `time` (rounded down).
    pub fn step_at(self, time: Time) -> u64 {
        time.0 / self.period_ns
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy_clock_is_20_ms_per_step() {
        let clock = StepClock::POLICY_50HZ;
        assert_eq!(clock.at(0), Time::ZERO);
        assert_eq!(clock.at(1).nanos(), 20_000_000);
        assert_eq!(clock.at(750).as_secs_f64(), 15.0);
        assert_eq!(clock.step_at(Time::from_nanos(39_999_999)), 1);
        assert_eq!(clock.step_at(Time::from_nanos(40_000_000)), 2);
        assert_eq!(StepClock::from_hz(50.0).ok(), Some(clock));
        assert_eq!(StepClock::from_hz(200.0).ok(), Some(StepClock::PHYSICS_200HZ));
    }

    #[test]
    fn step_times_round_trip_through_step_index() {
        let clock = StepClock::from_hz(60.0).expect("60 Hz is valid");
        assert_eq!(clock.period().nanos(), 16_666_667);
        for step in [0_u64, 1, 59, 60, 12_345] {
            assert_eq!(clock.step_at(clock.at(step)), step);
        }
    }

    #[test]
    fn bad_rates_and_times_are_rejected() {
        assert!(StepClock::from_hz(0.0).is_err());
        assert!(StepClock::from_hz(-50.0).is_err());
        assert!(StepClock::from_hz(f64::NAN).is_err());
        assert!(StepClock::from_period_nanos(0).is_err());
        assert!(Time::from_secs_f64(-1e-3).is_err());
        assert!(Time::from_secs_f64(f64::INFINITY).is_err());
        assert_eq!(Time::from_secs_f64(1.25).map(Time::nanos).ok(), Some(1_250_000_000));
    }

    #[test]
    fn foxglove_timestamps_split_seconds_and_nanoseconds() {
        let t = Time::from_nanos(3_000_000_123);
        let stamp = t.to_foxglove();
        assert_eq!((stamp.sec(), stamp.nsec()), (3, 123));
        assert_eq!(Time::from_foxglove(&stamp), t);
    }
}
