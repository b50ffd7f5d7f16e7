//! `cargo fuzz run checkpoint_framed`: see `xmmm_evals::fuzzing::checkpoint_framed` and docs/reliability.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| xmmm_evals::fuzzing::checkpoint_framed(data));
