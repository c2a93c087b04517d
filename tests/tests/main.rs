//! The cross-crate integration tests, one module per concern, linked into one test binary: each
//! binary links the whole workspace, so one instead of one per file saves minutes of linking and
//! gigabytes of disk. Run one module with `cargo test -p physhsi-tests --test integration <module>::`.

mod amp_object_features;
mod clip_mirror;
mod config_optional_keys;
mod deploy_input;
mod deploy_perception;
mod deploy_safety;
mod env_contract;
mod onnx_export;
mod recipes;
mod reward_at_chance;
mod sit_down_pinned;
mod sit_down_reference_actions;
mod sit_down_scenes;
mod sit_down_smoke;
mod sit_down_tracking;
mod stable_sitting;
mod third_party_task;
mod upright_assist;
