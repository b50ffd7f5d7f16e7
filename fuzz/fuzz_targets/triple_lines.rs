//! `cargo fuzz run triple_lines`: see `xmmm_evals::fuzzing::triple_lines` and docs/reliability.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| xmmm_evals::fuzzing::triple_lines(data));
