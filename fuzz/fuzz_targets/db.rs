//! The database loader on arbitrary bytes. The file carries a SHA-256 over its tensors and
//! metadata, so nearly every mutation would stop at the checksum; when the input is a
//! well-formed safetensors file with a 64-digit `sha256`, the target re-seals it (recomputes
//! the checksum the way populace documents it and writes it in place) before loading, so the
//! fuzzer reaches the decoding behind the check. Every input is also loaded as it is.
#![no_main]

use libfuzzer_sys::fuzz_target;
use safetensors::SafeTensors;
use sha2::{Digest, Sha256};
use std::path::Path;

/// The input with its checksum recomputed, when it has one to replace.
fn reseal(data: &[u8]) -> Option<Vec<u8>> {
    let n = usize::try_from(u64::from_le_bytes(data.get(..8)?.try_into().ok()?)).ok()?;
    let header_bytes = data.get(8..8usize.checked_add(n)?)?;
    let header: serde_json::Value = serde_json::from_slice(header_bytes).ok()?;
    let meta = header.pointer("/__metadata__/populace")?.as_str()?;
    let stored = header.pointer("/__metadata__/sha256")?.as_str()?;
    if stored.len() != 64 || !stored.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let st = SafeTensors::deserialize(data).ok()?;
    let mut tensors: Vec<(String, Vec<u8>)> = st
        .iter()
        .map(|(name, t)| (name.to_string(), t.data().to_vec()))
        .collect();
    tensors.sort_by(|a, b| a.0.cmp(&b.0));
    let mut h = Sha256::new();
    for (name, bytes) in &tensors {
        h.update(name.as_bytes());
        h.update(bytes);
    }
    h.update(meta.as_bytes());
    let digest: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    let at = header_bytes
        .windows(64)
        .position(|w| w == stored.as_bytes())?;
    let mut out = data.to_vec();
    out[8 + at..8 + at + 64].copy_from_slice(digest.as_bytes());
    Some(out)
}

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz.populace");
    let _ = populace::io::db::Database::from_bytes(data, path);
    if let Some(sealed) = reseal(data) {
        let _ = populace::io::db::Database::from_bytes(&sealed, path);
    }
});
