//! libFuzzer target `scene_build` (cargo fuzz run scene_build): see muslin_fuzz::Target::SceneBuild.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    muslin_fuzz::Target::SceneBuild.check(data);
});
