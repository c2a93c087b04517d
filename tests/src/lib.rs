//! Integration tests live in tests/tests; the crate's binary `physhsi-fixture` is the third-party CLI they drive.
