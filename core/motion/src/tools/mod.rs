//! Data-preparation tools of the paper's pipeline (§III-A) and for making new data from old:
//! zero-phase smoothing, object annotation from contact key frames, stage splitting, clip
//! inspection, left–right mirroring and time-scaling.

pub mod annotate;
pub mod inspect;
pub mod mirror;
pub mod retime;
pub mod smooth;
