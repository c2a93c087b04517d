//! Placeholder module doc, replaced by the lead.
