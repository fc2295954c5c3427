//! The `softjet` command line: check, run, compare and post-process case files.
fn main() {}
