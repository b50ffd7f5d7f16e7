//! Placeholder, replaced by the cycle benchmark.
fn main() {}
