//! libFuzzer target `facelist` (cargo fuzz run facelist): see muslin_fuzz::Target::FaceList.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::FaceList.check(data);
});
