//! The `sit_down` task: the G1 starts anywhere in the room, walks to a chair (a thin static
//! platform) and sits on it (paper appendix "Sit Down and Lie Down").

pub mod rewards;
