//! Simulator benchmarks (placeholder until written).
fn main() {}
