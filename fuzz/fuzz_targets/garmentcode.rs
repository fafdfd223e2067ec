//! libFuzzer target `garmentcode` (cargo fuzz run garmentcode): see muslin_fuzz::Target::GarmentCode.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::GarmentCode.check(data);
});
