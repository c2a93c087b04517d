//! The run's recipe: paper values (default) or the released code's values; see
//! [`physhsi_profile`].

pub use physhsi_profile::{Profile, UnknownProfile};
