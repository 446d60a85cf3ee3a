//! Benchmarks of the pour engine against peer libraries.

fn main() {}
