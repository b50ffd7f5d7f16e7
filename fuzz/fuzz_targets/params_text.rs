//! `cargo fuzz run params_text`: see `xmmm_evals::fuzzing::params_text` and docs/reliability.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| xmmm_evals::fuzzing::params_text(data));
