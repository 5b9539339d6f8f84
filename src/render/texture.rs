//! Base-colour textures for the rasterizer: decoded once per image (cached by the image's
//! shared bytes), sampled bilinearly with wrapping, and the per-triangle UVs of a model.

use crate::model::{Model, Picture};
use std::sync::{Arc, Mutex, Weak};

/// A decoded texture: sRGB bytes, row-major from the image's top.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// RGB per pixel.
    pub rgb: Vec<[u8; 3]>,
}

impl Texture {
    /// The colour at `uv` (glTF convention: v = 0 at the image's top), bilinear between
    /// pixel centres, repeating outside [0, 1] (glTF's default wrap).
    #[inline]
    pub fn sample(&self, uv: [f32; 2]) -> [f32; 3] {
        let (w, h) = (self.width as f32, self.height as f32);
        let x = uv[0] * w - 0.5;
        let y = uv[1] * h - 0.5;
        let (fx, fy) = (x.floor(), y.floor());
        let (tx, ty) = (x - fx, y - fy);
        let wrap = |i: f32, n: usize| (i as i64).rem_euclid(n as i64) as usize;
        let (x0, y0) = (wrap(fx, self.width), wrap(fy, self.height));
        let (x1, y1) = ((x0 + 1) % self.width, (y0 + 1) % self.height);
        let px = |x: usize, y: usize| self.rgb[y * self.width + x];
        let (a, b, c, d) = (px(x0, y0), px(x1, y0), px(x0, y1), px(x1, y1));
        let mut out = [0f32; 3];
        for k in 0..3 {
            let top = a[k] as f32 + (b[k] as f32 - a[k] as f32) * tx;
            let bottom = c[k] as f32 + (d[k] as f32 - c[k] as f32) * tx;
            out[k] = top + (bottom - top) * ty;
        }
        out
    }
}

/// Largest texture side decoded (pixels).
const MAX_TEXTURE_SIDE: u32 = 16_384;

type Cache = Vec<(Weak<Vec<u8>>, Option<Arc<Texture>>)>;
static CACHE: Mutex<Cache> = Mutex::new(Vec::new());

/// The picture decoded (PNG or JPEG, told apart by their bytes: the `image` crate is built
/// with those two), or `None` when it cannot be (a KTX2, a WebP, a broken file): the body is
/// then drawn in clay. Decoded once while any model holds the picture's bytes.
pub fn decode(p: &Picture) -> Option<Arc<Texture>> {
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    cache.retain(|(w, _)| w.strong_count() > 0);
    if let Some((_, t)) = cache
        .iter()
        .find(|(w, _)| w.upgrade().is_some_and(|b| Arc::ptr_eq(&b, &p.bytes)))
    {
        return t.clone();
    }
    let t = image::load_from_memory(&p.bytes)
        .ok()
        .filter(|i| i.width() > 0 && i.height() > 0)
        .filter(|i| i.width() <= MAX_TEXTURE_SIDE && i.height() <= MAX_TEXTURE_SIDE)
        .map(|i| {
            let i = i.to_rgb8();
            Arc::new(Texture {
                width: i.width() as usize,
                height: i.height() as usize,
                rgb: i.pixels().map(|p| p.0).collect(),
            })
        });
    cache.push((Arc::downgrade(&p.bytes), t.clone()));
    t
}

/// A model's texturing for the rasterizer: the UVs of every triangle's corners, which
/// texture each triangle shows (an index into `textures`, or `None`), and the textures with
/// their base colour factors.
#[derive(Debug, Clone)]
pub struct Textured {
    /// UVs per triangle corner, parallel to the mesh's triangles.
    pub uvs: Vec<[[f32; 2]; 3]>,
    /// Texture per triangle.
    pub which: Vec<Option<u16>>,
    /// The decoded textures and their materials' base colour factors (RGB).
    pub textures: Vec<(Arc<Texture>, [f32; 3])>,
}

impl Textured {
    /// The texturing of `model`, when it has UVs and a material with a base colour texture
    /// that decodes.
    pub fn of(model: &Model) -> Option<Textured> {
        let layout = model.layout.as_ref()?;
        let look = model.look.as_ref()?;
        if layout.triangles.len() != model.mesh.triangles.len() {
            return None;
        }
        let mut textures = Vec::new();
        let mut which = vec![None; layout.triangles.len()];
        let mut set_of = Vec::new();
        for part in layout.parts_or_whole() {
            let Some(base) = part.material.and_then(|m| look.base_color(m)) else {
                continue;
            };
            let Some((picture, set)) = base.texture else {
                continue;
            };
            if set >= layout.uvs.len() {
                continue;
            }
            let Some(t) = decode(picture) else { continue };
            let f = base.factor;
            textures.push((t, [f[0], f[1], f[2]]));
            set_of.push(set);
            let k = (textures.len() - 1) as u16;
            let end = (part.first_triangle + part.triangle_count).min(which.len());
            for w in &mut which[part.first_triangle.min(end)..end] {
                *w = Some(k);
            }
        }
        if textures.is_empty() {
            return None;
        }
        let uvs = layout
            .triangles
            .iter()
            .zip(&which)
            .map(|(t, w)| match w {
                Some(k) => {
                    let set = &layout.uvs[set_of[*k as usize]];
                    t.map(|v| set.get(v as usize).copied().unwrap_or([0.0; 2]))
                }
                None => [[0.0; 2]; 3],
            })
            .collect();
        Some(Textured {
            uvs,
            which,
            textures,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_sampling_wraps_and_blends() {
        let t = Texture {
            width: 2,
            height: 1,
            rgb: vec![[0, 0, 0], [200, 100, 50]],
        };
        assert_eq!(t.sample([0.25, 0.5]), [0.0; 3]);
        assert_eq!(t.sample([0.75, 0.5]), [200.0, 100.0, 50.0]);
        assert_eq!(t.sample([0.5, 0.5]), [100.0, 50.0, 25.0]);
        // Repeats: u = 1.25 is u = 0.25; u = 0 blends the last column into the first.
        assert_eq!(t.sample([1.25, 0.5]), t.sample([0.25, 0.5]));
        assert_eq!(t.sample([0.0, 0.5]), [100.0, 50.0, 25.0]);
    }
}
