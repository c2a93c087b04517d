//! The stylized-locomotion task observation: the velocity command (v_x, v_y, ω_z), in every
//! history slot (spec §2.2: the release puts it at the start of each slot; here it follows the
//! slot's proprioception, as every task block does). No scene object is observed.

use crate::rewards::command;
use physhsi_core::task::{ObjectEstimate, ObsSchema, Observation, Snapshot};

/// The 3-D command term.
#[derive(Debug, Clone, Copy, Default)]
pub struct CommandObservation;

impl Observation for CommandObservation {
    fn schema(&self) -> ObsSchema {
        ObsSchema::new([("command".to_string(), 3)])
    }

    fn write(&self, s: &Snapshot, _objects: &[ObjectEstimate], out: &mut Vec<f32>) {
        out.extend_from_slice(&command(s));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use physhsi_core::task::test_support::resting_snapshot;

    #[test]
    fn it_writes_the_published_command() {
        let mut s = resting_snapshot();
        s.task_state = vec![0.4, -0.3, 0.25];
        let mut out = Vec::new();
        CommandObservation.write(&s, &[], &mut out);
        assert_eq!(out, [0.4, -0.3, 0.25]);
        assert_eq!(CommandObservation.schema().dim(), 3);
    }
}
