//! `cargo fuzz run checkpoint_bytes`: see `xmmm_evals::fuzzing::checkpoint_bytes` and docs/reliability.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| xmmm_evals::fuzzing::checkpoint_bytes(data));
