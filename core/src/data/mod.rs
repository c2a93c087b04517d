//! `physhsi data …`: the motion crate's tools, plus the ones that need the simulator: the
//! kinematic replay to MCAP and the physics checks (reference holds, the physics step's fidelity,
//! the feet's contact fidelity).

mod check;
mod contact_fidelity;
mod joints;
mod replay;
mod step_fidelity;

use clap::Subcommand;

/// Motion-data commands.
#[derive(Debug, Subcommand)]
pub enum DataCli {
    /// Import, export, annotate, split, smooth, inspect (motion crate).
    #[command(flatten)]
    Motion(physhsi_motion::cli::DataCommand),
    /// Replay a clip kinematically (robot and object) into an MCAP file for Foxglove.
    Replay(replay::ReplayArgs),
    /// Start the simulator from reference states of every clip, hold the reference pose with PD,
    /// and report per skill how far the pelvis drifts.
    Check(check::CheckArgs),
    /// Compare a coarser physics step with the release's 5 ms explicit PD law on open-loop
    /// clip tracking, against the divergence a 1 mrad perturbation causes.
    StepFidelity(step_fidelity::StepFidelityArgs),
    /// Replay walking clips open-loop and measure how much the stance feet slip and spin
    /// (speed of the physics settings beside it; `--mujoco` runs the same starts in MuJoCo).
    ContactFidelity(contact_fidelity::ContactFidelityArgs),
    /// Print the G1's joint table as JSON: names in joint order, PD gains, effort and position
    /// limits, standing and seated default angles.
    Joints(joints::JointsArgs),
}

impl DataCli {
    /// Runs the command.
    pub fn run(self) -> anyhow::Result<()> {
        match self {
            DataCli::Motion(c) => c.run(),
            DataCli::Replay(a) => replay::run(&a),
            DataCli::Check(a) => check::run(&a),
            DataCli::StepFidelity(a) => step_fidelity::run(&a),
            DataCli::ContactFidelity(a) => contact_fidelity::run(&a),
            DataCli::Joints(a) => joints::run(&a),
        }
    }
}
