//! Loading a glTF document's buffers: the GLB binary chunk, `data:` URIs, and files beside
//! the model.
//!
//! Done here rather than with `gltf::import_buffers`, which panics on a URI whose
//! percent-encoding is not UTF-8 and reads external files whole whatever their size (a buffer
//! URI of `/dev/zero` never returns).

use crate::error::{Error, Location, Result};
use crate::io::{Confine, MAX_MODEL_BYTES, open_bounded};
use base64::Engine as _;
use std::path::Path;

/// Every buffer of `doc`, each at least its declared length (padded to 4 bytes as glTF
/// aligns). External files resolve against `base`'s folder and are opened only when its
/// check allows them; `None` refuses them (a GLB embedded in another file must be
/// self-contained). All buffers together may hold at most
/// [`MAX_MODEL_BYTES`].
///
/// # Errors
/// [`Error::Limit`] for a buffer declaring more than the limit; [`Error::Format`] naming the
/// buffer for a missing binary chunk, a malformed `data:` URI, an unsupported scheme, or data
/// shorter than declared, or an external file the check refuses; [`Error::Io`] for an external
/// file that cannot be read.
pub(super) fn load(
    doc: &gltf::Document,
    base: Option<(&Path, Confine)>,
    mut blob: Option<Vec<u8>>,
    path: &Path,
) -> Result<Vec<Vec<u8>>> {
    let mut out = Vec::new();
    let mut budget = MAX_MODEL_BYTES;
    for buffer in doc.buffers() {
        let i = buffer.index();
        let at = || Location::Pointer(format!("/buffers/{i}"));
        let declared = buffer.length() as u64;
        if declared > budget {
            return Err(Error::limit(
                format!("{} (buffer {i})", path.display()),
                format!("the buffer declares {declared} bytes"),
                format!("{MAX_MODEL_BYTES} bytes in all buffers"),
                "the file is corrupt or not a character model; export it again",
            ));
        }
        let mut data = match buffer.source() {
            gltf::buffer::Source::Bin => blob.take().ok_or_else(|| {
                Error::format(
                    path,
                    at(),
                    "the buffer refers to the GLB's binary chunk, but there is none (or it is already used)",
                    "export the file again",
                )
            })?,
            gltf::buffer::Source::Uri(uri) => from_uri(uri, base, declared, path, &at)?,
        };
        if (data.len() as u64) < declared {
            return Err(Error::format(
                path,
                at(),
                format!(
                    "buffer {i} should hold {declared} bytes but has {}",
                    data.len()
                ),
                "the file (or its .bin) is truncated; copy or export it again",
            ));
        }
        budget = budget.saturating_sub(data.len() as u64);
        while data.len() % 4 != 0 {
            data.push(0);
        }
        out.push(data);
    }
    Ok(out)
}

/// The bytes of a buffer URI; an external file is read only up to the `declared` length the
/// buffer needs.
fn from_uri(
    uri: &str,
    base: Option<(&Path, Confine)>,
    declared: u64,
    path: &Path,
    at: &dyn Fn() -> Location,
) -> Result<Vec<u8>> {
    if uri.starts_with("data:") {
        return decode_data_uri(uri, path, at);
    }
    let rel = match uri
        .strip_prefix("file://")
        .or_else(|| uri.strip_prefix("file:"))
    {
        Some(p) => p,
        None if uri.contains(':') => {
            return Err(Error::format(
                path,
                at(),
                format!("unsupported buffer URI scheme in {:?}", short(uri)),
                "keep buffers in the GLB, in a data: URI or in a .bin file beside the model",
            ));
        }
        None => uri,
    };
    let Some(name) = percent_decode(rel) else {
        return Err(Error::format(
            path,
            at(),
            format!(
                "the buffer URI {:?} is not valid percent-encoded UTF-8",
                short(uri)
            ),
            "the file is corrupt; export it again",
        ));
    };
    let Some((base, confine)) = base else {
        return Err(Error::format(
            path,
            at(),
            format!(
                "the embedded model refers to an external file {:?}",
                short(&name)
            ),
            "an embedded model must keep its buffers inside; write it again with populace",
        ));
    };
    let file = confine(&base.join(&name)).map_err(|e| match e {
        Error::Invalid { msg, hint, .. } => Error::format(
            path,
            at(),
            format!("the buffer's file {:?} {msg}", short(&name)),
            hint,
        ),
        other => other,
    })?;
    read_prefix(&file, declared)
}

/// The bytes of a base64 `data:` URI (a buffer's or an image's, which `at` names).
///
/// # Errors
/// [`Error::Format`] for a URI that is not base64 or whose data is malformed.
pub(super) fn decode_data_uri(
    uri: &str,
    path: &Path,
    at: &dyn Fn() -> Location,
) -> Result<Vec<u8>> {
    let rest = uri.strip_prefix("data:").unwrap_or(uri);
    let Some((_, b64)) = rest.split_once(";base64,") else {
        return Err(Error::format(
            path,
            at(),
            "a data: URI that is not base64",
            "export the data as a GLB binary chunk or a base64 data URI",
        ));
    };
    base64::engine::general_purpose::STANDARD
        .decode(b64)
        .map_err(|e| {
            Error::format(
                path,
                at(),
                format!("the base64 data is malformed: {e}"),
                "the file is corrupt; export it again",
            )
        })
}

/// The first `n` bytes of `file` (fewer if it is shorter); never more, whatever the file is.
fn read_prefix(file: &Path, n: u64) -> Result<Vec<u8>> {
    use std::io::Read;
    let f = open_bounded(file, u64::MAX)?;
    let size = f.metadata().map_or(0, |m| m.len()).min(n);
    let mut data = Vec::with_capacity(usize::try_from(size).unwrap_or(0));
    f.take(n)
        .read_to_end(&mut data)
        .map_err(|e| Error::io(file, e))?;
    Ok(data)
}

/// `s` with `%XX` escapes decoded, or `None` when an escape is malformed or the result is
/// not UTF-8.
pub(super) fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b.get(i + 1..i + 3)?;
            if !hex.iter().all(u8::is_ascii_hexdigit) {
                return None;
            }
            out.push(u8::from_str_radix(std::str::from_utf8(hex).ok()?, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// At most 80 characters of a URI for a message (data URIs can be megabytes).
fn short(s: &str) -> String {
    match s.char_indices().nth(80) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding_refuses_bad_escapes_and_non_utf8() {
        assert_eq!(percent_decode("a%20b.bin").as_deref(), Some("a b.bin"));
        assert_eq!(percent_decode("%ff"), None);
        assert_eq!(percent_decode("%4"), None);
        assert_eq!(percent_decode("%zz"), None);
        assert_eq!(percent_decode("%+f"), None);
        assert_eq!(short(&"x".repeat(100)).len(), 83);
    }
}
