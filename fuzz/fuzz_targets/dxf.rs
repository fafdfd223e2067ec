//! libFuzzer target `dxf` (cargo fuzz run dxf): see muslin_fuzz::Target::Dxf.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::Dxf.check(data);
});
