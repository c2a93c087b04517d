//! Data-preparation tools of the paper's pipeline (§III-A): zero-phase smoothing, object
//! annotation from contact key frames, stage splitting, and clip inspection.

pub mod annotate;
pub mod inspect;
pub mod smooth;
