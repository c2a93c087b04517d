//! Motion data for physhsi: the torch `.pt` importer, the canonical clip format, the motion
//! library (interpolation, rate conversion, derived quantities, RSI states), the AMP
//! discriminator features and reference windows, and the data-preparation tools.

pub mod bench;
pub mod cli;
pub mod clip;
pub mod derived;
pub mod export;
pub mod features;
pub mod format;
pub mod import;
pub mod interp;
pub mod joints;
pub mod library;
pub mod npy;
pub mod objects;
pub mod pt;
pub mod rsi;
pub mod sample;
pub mod skills;
pub mod tools;
pub mod windows;

#[cfg(test)]
mod tests;
