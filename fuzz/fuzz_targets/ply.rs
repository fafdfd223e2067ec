//! libFuzzer target `ply` (cargo fuzz run ply): see muslin_fuzz::Target::Ply.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::Ply.check(data);
});
