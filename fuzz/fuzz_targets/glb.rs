//! The glTF/GLB reader on arbitrary bytes (binary or JSON), then the checks `io::load` runs.
//! The path's folder does not exist, so relative buffer URIs resolve to nothing.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("/nonexistent-populace-fuzz/fuzz.glb");
    if let Ok(model) = populace::io::glb::parse(data, path) {
        let _ = model.mesh.ensure_usable("fuzz.glb");
    }
});
