//! Float functions, `libm`'s on every target: with or without the standard library the same
//! pure-Rust code gives the same bits on every platform (the platform's math library differs
//! in the last bit between x86-64 and arm64, which a seeded simulation then amplifies; see
//! the crate's `std` feature).

pub(crate) use libm::{acos, atan2, cos, floor, round, sin, sqrt};
