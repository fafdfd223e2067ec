//! libFuzzer target `svg` (cargo fuzz run svg): see muslin_fuzz::Target::Svg.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::Svg.check(data);
});
