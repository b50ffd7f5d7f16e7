//! `cargo fuzz run scenario_text`: see `xmmm_evals::fuzzing::scenario_text` and docs/reliability.md.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| xmmm_evals::fuzzing::scenario_text(data));
