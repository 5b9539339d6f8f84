//! How a model looks: its materials, textures, samplers and images, kept as glTF-ready data
//! so a writer puts them back as they came, and the renderer can find the base colour.
//!
//! Materials, textures and samplers are kept as the file's glTF JSON objects (their indices
//! refer to this look's own lists); images keep their encoded bytes, never decoded here.

use serde_json::Value;
use std::path::PathBuf;
use std::sync::Arc;

/// Where an image came from.
#[derive(Debug, Clone, PartialEq)]
pub enum ImageSource {
    /// Inside the model file (a GLB buffer view or a `data:` URI).
    Embedded,
    /// A file beside the model: the URI as the file wrote it and the path it resolved to.
    External {
        /// The URI as written (relative to the model file).
        uri: String,
        /// The file it names.
        path: PathBuf,
    },
}

/// One image of a look.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// The image's name, if any.
    pub name: Option<String>,
    /// MIME type (`image/png`, `image/jpeg`, ...).
    pub mime: String,
    /// The encoded image (shared: every body made from one reference holds the same bytes).
    pub bytes: Arc<Vec<u8>>,
    /// Where it came from.
    pub source: ImageSource,
}

/// A model's materials and what they draw with.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Look {
    /// glTF material objects (texture indices into `textures`).
    pub materials: Vec<Value>,
    /// glTF texture objects (`source` into `images`, `sampler` into `samplers`).
    pub textures: Vec<Value>,
    /// glTF sampler objects.
    pub samplers: Vec<Value>,
    /// The images.
    pub images: Vec<Picture>,
    /// glTF extensions the materials and textures use (`KHR_texture_transform`, ...).
    pub extensions: Vec<String>,
}

/// A material's base colour: its factor and, if textured, the image and UV set.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseColor<'a> {
    /// `baseColorFactor` (linear RGBA; white when absent).
    pub factor: [f32; 4],
    /// The base colour texture's image and its `texCoord` set.
    pub texture: Option<(&'a Picture, usize)>,
}

impl Look {
    /// True when there is nothing to keep.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty() && self.images.is_empty()
    }

    /// The base colour of material `m` (`None` when there is no such material).
    pub fn base_color(&self, m: usize) -> Option<BaseColor<'_>> {
        let pbr = self.materials.get(m)?.get("pbrMetallicRoughness");
        let factor = pbr
            .and_then(|p| p.get("baseColorFactor"))
            .and_then(Value::as_array)
            .filter(|a| a.len() == 4)
            .map_or([1.0; 4], |a| {
                let mut f = [1.0f32; 4];
                for (k, x) in a.iter().enumerate() {
                    f[k] = x.as_f64().unwrap_or(1.0) as f32;
                }
                f
            });
        let texture = pbr.and_then(|p| p.get("baseColorTexture")).and_then(|t| {
            let set = t.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as usize;
            let tex = self.textures.get(t.get("index")?.as_u64()? as usize)?;
            let img = self.images.get(tex.get("source")?.as_u64()? as usize)?;
            Some((img, set))
        });
        Some(BaseColor { factor, texture })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn base_color_follows_texture_to_image() {
        let look = Look {
            materials: vec![
                json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0, "texCoord": 1}}}),
                json!({"pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.25, 1.0, 1.0]}}),
            ],
            textures: vec![json!({"source": 0})],
            images: vec![Picture {
                name: Some("checker".into()),
                mime: "image/png".into(),
                bytes: Arc::new(vec![1, 2, 3]),
                source: ImageSource::Embedded,
            }],
            ..Default::default()
        };
        let b = look.base_color(0).unwrap();
        assert_eq!(b.factor, [1.0; 4]);
        let (img, set) = b.texture.unwrap();
        assert_eq!((img.name.as_deref(), set), (Some("checker"), 1));
        let b = look.base_color(1).unwrap();
        assert_eq!((b.factor[1], b.texture.is_none()), (0.25, true));
        assert!(look.base_color(2).is_none());
    }
}
