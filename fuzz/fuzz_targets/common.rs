//! Shared by the fuzz targets: the entry points the binary runs on each kind of input,
//! so that a target and the bounded pass in `cargo test` (tests/fuzz_inputs.rs) check
//! the same code. The records are read by the library's readers (`trackride::records`).

#[path = "../../crates/trackride-cli/tests/fuzz_entry.rs"]
#[allow(dead_code)]
pub mod entry;
