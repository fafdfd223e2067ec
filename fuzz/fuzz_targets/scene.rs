//! libFuzzer target `scene` (cargo fuzz run scene): see muslin_fuzz::Target::Scene.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::Scene.check(data);
});
