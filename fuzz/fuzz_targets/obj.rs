//! libFuzzer target `obj` (cargo fuzz run obj): see muslin_fuzz::Target::Obj.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::Obj.check(data);
});
