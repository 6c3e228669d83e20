//! Benchmarks of the per-step loop (being written).
fn main() {}
