//! Motion data for physhsi: the torch `.pt` importer, the canonical clip format, the motion
//! library (interpolation, rate conversion, derived quantities, RSI states), the AMP
//! discriminator features and reference windows, and the data-preparation tools.

pub mod clip;
pub mod format;
pub mod import;
pub mod joints;
pub mod npy;
pub mod objects;
pub mod pt;
pub mod skills;
