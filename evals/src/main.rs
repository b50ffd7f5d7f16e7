//! The `xmmm` command-line program.
fn main() {}
