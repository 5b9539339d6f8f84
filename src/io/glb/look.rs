//! A glTF document's materials, textures, samplers and images in ([`read`]) and out
//! ([`write`]).
//!
//! The JSON objects are kept as the file wrote them; only image sources change hands: an
//! embedded image (buffer view or `data:` URI) becomes bytes, an external one is read from
//! beside the model (through the load's confinement) and remembered with its URI. Writing puts
//! the bytes back into the GLB's binary chunk, or, for an external image when asked, names a
//! file beside the output (which [`crate::io::save`] copies or the caller provides).

use crate::error::{Error, Location, Result};
use crate::io::{Confine, read_bounded};
use crate::model::{ImageSource, Look, Picture};
use serde_json::{Value, json};
use std::path::Path;
use std::sync::Arc;

/// Largest image read (bytes): a 16k x 16k PNG is far below it.
pub const MAX_IMAGE_BYTES: u64 = 256 << 20;

/// The document's look, or `None` when it has no material and no image.
///
/// # Errors
/// [`Error::Format`] naming the image (`/images/i`) when its bytes are outside their buffer,
/// its `data:` URI is malformed, or its file is missing, refused or unreadable.
pub(super) fn read(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    base: Option<(&Path, Confine)>,
    path: &Path,
) -> Result<Option<Look>> {
    let json = doc.as_json();
    if json.materials.is_empty() && json.images.is_empty() {
        return Ok(None);
    }
    let to_values = |v: serde_json::Result<Value>| match v {
        Ok(Value::Array(a)) => a,
        _ => Vec::new(),
    };
    let mut look = Look {
        materials: to_values(serde_json::to_value(&json.materials)),
        textures: to_values(serde_json::to_value(&json.textures)),
        samplers: to_values(serde_json::to_value(&json.samplers)),
        images: Vec::new(),
        extensions: json
            .extensions_used
            .iter()
            .filter(|e| is_look_extension(e))
            .cloned()
            .collect(),
    };
    for img in doc.images() {
        let at = || Location::Pointer(format!("/images/{}", img.index()));
        let name = img.name().map(str::to_string);
        let picture = match img.source() {
            gltf::image::Source::View { view, mime_type } => {
                // A database's reference keeps where an external image came from (see
                // [`write`]), so bodies made from it can copy or reference it again.
                let origin = img
                    .extras()
                    .as_ref()
                    .filter(|_| base.is_none())
                    .and_then(|r| serde_json::from_str::<Value>(r.get()).ok())
                    .and_then(|v| v.get(ORIGIN_KEY)?.as_str().map(str::to_string));
                let data = buffers
                    .get(view.buffer().index())
                    .and_then(|b| b.get(view.offset()..view.offset().checked_add(view.length())?));
                let Some(data) = data else {
                    return Err(Error::format(
                        path,
                        at(),
                        "the image's bytes lie outside its buffer",
                        "the file is truncated or corrupt; export it again",
                    ));
                };
                Picture {
                    name,
                    mime: mime_type.to_string(),
                    bytes: Arc::new(data.to_vec()),
                    source: match origin {
                        Some(uri) => ImageSource::External {
                            path: std::path::PathBuf::from(uri_file_name(&uri)),
                            uri,
                        },
                        None => ImageSource::Embedded,
                    },
                }
            }
            gltf::image::Source::Uri { uri, mime_type } => {
                let mime = mime_type
                    .map(str::to_string)
                    .or_else(|| mime_of(uri))
                    .unwrap_or_else(|| "image/png".into());
                if uri.starts_with("data:") {
                    let bytes = super::buffers::decode_data_uri(uri, path, &at)?;
                    Picture {
                        name,
                        mime,
                        bytes: Arc::new(bytes),
                        source: ImageSource::Embedded,
                    }
                } else {
                    external(uri, mime, name, base, path, &at)?
                }
            }
        };
        look.images.push(picture);
    }
    Ok(Some(look))
}

/// The image `extras` key under which a database's reference records an embedded image's
/// original URI.
const ORIGIN_KEY: &str = "populace_uri";

/// The file name at the end of a URI (percent-decoded when it can be).
fn uri_file_name(uri: &str) -> String {
    let last = uri.rsplit('/').next().unwrap_or(uri);
    super::buffers::percent_decode(last).unwrap_or_else(|| last.to_string())
}

/// Extensions of materials and textures, kept with the look (mesh and geometry extensions
/// are not: populace writes plain geometry).
fn is_look_extension(e: &str) -> bool {
    e.starts_with("KHR_materials_")
        || e.starts_with("KHR_texture_")
        || e.starts_with("EXT_texture_")
}

/// The MIME type a file name implies.
fn mime_of(uri: &str) -> Option<String> {
    let lower = uri.to_ascii_lowercase();
    [
        (".png", "image/png"),
        (".jpg", "image/jpeg"),
        (".jpeg", "image/jpeg"),
        (".webp", "image/webp"),
        (".ktx2", "image/ktx2"),
    ]
    .iter()
    .find(|(ext, _)| lower.ends_with(ext))
    .map(|(_, m)| m.to_string())
}

fn external(
    uri: &str,
    mime: String,
    name: Option<String>,
    base: Option<(&Path, Confine)>,
    path: &Path,
    at: &dyn Fn() -> Location,
) -> Result<Picture> {
    let refuse = |msg: String, hint: &str| Error::format(path, at(), msg, hint);
    let rel = uri.strip_prefix("file://").unwrap_or(uri);
    if rel.contains(':') {
        return Err(refuse(
            format!("unsupported image URI scheme in {uri:?}"),
            "keep images in the GLB, in a data: URI or in a file beside the model",
        ));
    }
    let Some(rel) = super::buffers::percent_decode(rel) else {
        return Err(refuse(
            format!("the image URI {uri:?} is not valid percent-encoded UTF-8"),
            "the file is corrupt; export it again",
        ));
    };
    let Some((base, confine)) = base else {
        return Err(refuse(
            format!("the embedded model refers to an external image {rel:?}"),
            "an embedded model must keep its images inside; write it again with populace",
        ));
    };
    let file = confine(&base.join(&rel)).map_err(|e| match e {
        Error::Invalid { msg, hint, .. } => {
            refuse(format!("the image's file {rel:?} {msg}"), &hint)
        }
        other => other,
    })?;
    if !file.is_file() {
        return Err(refuse(
            format!("the texture {rel:?} is not there ({})", file.display()),
            "put the texture beside the model as the file names it, or embed it (export as GLB with images packed)",
        ));
    }
    let bytes = read_bounded(&file, MAX_IMAGE_BYTES)?;
    Ok(Picture {
        name,
        mime,
        bytes: Arc::new(bytes),
        source: ImageSource::External {
            uri: uri.to_string(),
            path: file,
        },
    })
}

/// How a writer stores a look's external images.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ImagePolicy {
    /// Every image inside the GLB.
    #[default]
    Embed,
    /// External images stay external: named by their file name, to be copied beside the
    /// output ([`crate::io::save`] does).
    Copy,
    /// External images stay external: named by the URI they came with, which the caller
    /// makes resolve (the output is written beside the source, or the files are shared).
    Reference,
}

impl ImagePolicy {
    /// The three policies by their names (`copy`, `embed`, `reference`), as the CLI's
    /// `--images`, the workstation's `images` command and the scripts' `images` option
    /// spell them.
    pub const NAMES: [(&'static str, ImagePolicy); 3] = [
        ("copy", ImagePolicy::Copy),
        ("embed", ImagePolicy::Embed),
        ("reference", ImagePolicy::Reference),
    ];

    /// The policy named `name` (see [`ImagePolicy::NAMES`]).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming `what` (the option or command) and the three names.
    pub fn parse(name: &str, what: &str) -> Result<ImagePolicy> {
        Self::NAMES
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, p)| *p)
            .ok_or_else(|| {
                Error::invalid(
                    what,
                    format!("{name:?} is not an image policy"),
                    "use copy (external images beside the output), embed (inside the GLB) or reference (the URI they came with)",
                )
            })
    }

    /// The policy's name (see [`ImagePolicy::NAMES`]).
    pub fn name(self) -> &'static str {
        match self {
            ImagePolicy::Copy => "copy",
            ImagePolicy::Embed => "embed",
            ImagePolicy::Reference => "reference",
        }
    }
}

/// The file name an external image is written or copied under, beside the output.
pub fn copied_name(p: &Picture) -> Option<String> {
    match &p.source {
        ImageSource::External { path, .. } => path
            .file_name()
            .and_then(|n| n.to_str())
            .map(str::to_string),
        ImageSource::Embedded => None,
    }
}

/// The file name an embedded image is written under when a format needs files (an OBJ's
/// `.mtl`): its name (or `texture_I`) with the extension of its type.
pub fn embedded_name(p: &Picture, i: usize) -> String {
    let stem: String = p
        .name
        .as_deref()
        .unwrap_or("")
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let stem = if stem.is_empty() {
        format!("texture_{i}")
    } else {
        stem
    };
    let ext = match p.mime.as_str() {
        "image/jpeg" => "jpg",
        "image/webp" => "webp",
        "image/ktx2" => "ktx2",
        _ => "png",
    };
    format!("{stem}.{ext}")
}

/// The file an image is known by beside an output: its own file name, or
/// [`embedded_name`].
pub fn file_name(p: &Picture, i: usize) -> String {
    copied_name(p).unwrap_or_else(|| embedded_name(p, i))
}

/// The look's JSON lists (`materials`, `textures`, `samplers`, `images`) and extensions, with
/// image bytes appended through `view` (bytes -> buffer view index). With `origin`, an
/// external image embedded keeps its URI in the image's `extras` (the database's reference
/// does: read back from the database, the image is external again, with the database's
/// bytes).
pub(super) fn write(
    look: &Look,
    policy: ImagePolicy,
    origin: bool,
    view: &mut dyn FnMut(&[u8]) -> usize,
) -> Vec<(&'static str, Value)> {
    let mut images = Vec::new();
    for p in &look.images {
        let mut img = match (&p.source, policy) {
            (ImageSource::External { uri, .. }, ImagePolicy::Reference) => json!({ "uri": uri }),
            (ImageSource::External { .. }, ImagePolicy::Copy) => {
                let name = copied_name(p).unwrap_or_else(|| "texture.png".into());
                json!({ "uri": percent_encode(&name) })
            }
            (ImageSource::External { uri, .. }, ImagePolicy::Embed) if origin => {
                let mut origin = serde_json::Map::new();
                origin.insert(ORIGIN_KEY.into(), json!(uri));
                json!({ "bufferView": view(&p.bytes), "mimeType": p.mime, "extras": origin })
            }
            _ => json!({ "bufferView": view(&p.bytes), "mimeType": p.mime }),
        };
        if let Some(n) = &p.name {
            img["name"] = json!(n);
        }
        images.push(img);
    }
    let mut out = Vec::new();
    for (key, list) in [
        ("materials", look.materials.clone()),
        ("textures", look.textures.clone()),
        ("samplers", look.samplers.clone()),
        ("images", images),
    ] {
        if !list.is_empty() {
            out.push((key, Value::Array(list)));
        }
    }
    out
}

/// A file name as a URI path (spaces and other reserved characters escaped).
fn percent_encode(name: &str) -> String {
    let mut s = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_types() {
        assert_eq!(mime_of("a/B.JPG").as_deref(), Some("image/jpeg"));
        assert_eq!(mime_of("x.bmp"), None);
        assert_eq!(percent_encode("skin tex.png"), "skin%20tex.png");
        assert!(is_look_extension("KHR_texture_transform"));
        assert!(!is_look_extension("KHR_draco_mesh_compression"));
    }

    #[test]
    fn policies_read_back_by_name() {
        for (n, p) in ImagePolicy::NAMES {
            assert_eq!(ImagePolicy::parse(n, "--images").unwrap(), p);
            assert_eq!(p.name(), n);
        }
        let e = ImagePolicy::parse("inline", "--images")
            .unwrap_err()
            .to_string();
        assert!(e.contains("--images") && e.contains("\"inline\""), "{e}");
    }
}
