//! Integration tests of rs-curves: the reference table and the property tests.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod boundary;
mod properties;
mod reference;
