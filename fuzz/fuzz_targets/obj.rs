//! The OBJ reader on arbitrary bytes, then the checks `io::load` runs on what it returns.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = populace::io::obj::parse(data, Path::new("fuzz.obj")) {
        let _ = mesh.ensure_usable("fuzz.obj");
        let _ = mesh.validate();
    }
});
