//! libFuzzer target `stl` (cargo fuzz run stl): see muslin_fuzz::Target::Stl.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::Stl.check(data);
});
