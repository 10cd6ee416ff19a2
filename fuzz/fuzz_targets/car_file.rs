//! Car-file parsing and validation never panic, whatever the bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        if let Ok(spec) = gripline::CarSpec::from_toml_str(text, "fuzz.toml") {
            let _ = spec.validate();
        }
    }
});
