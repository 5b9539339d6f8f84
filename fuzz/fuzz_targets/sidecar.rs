//! The landmarks sidecar reader on arbitrary bytes, then its check against a mesh and a write
//! back (what `io::load` and `io::save` do with it).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.landmarks.json");
    if let Ok(lm) = populace::io::sidecar::parse(data, path) {
        let _ = lm.check(1000);
        let text = populace::io::sidecar::to_string(&lm);
        let back = populace::io::sidecar::parse(text.as_bytes(), path)
            .expect("a written sidecar reads back");
        assert_eq!(back.landmarks.len(), lm.landmarks.len());
    }
});
