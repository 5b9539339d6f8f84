//! The z-buffered triangle rasterizer, parallel over bands of rows.
//!
//! Triangles are binned by the bands of rows they touch; each band (its colour and depth rows)
//! is then filled by one rayon task, background first, so no two threads ever write the same
//! pixel and no locking is needed. Coverage is tested at pixel centres with edge functions
//! evaluated relative to the triangle's bounding box (small numbers, so `f32` stays exact
//! enough even at 4x supersampling of a 4K image).

use super::setup::Tri;
use super::texture::Texture;
use super::{Image, Rgb};
use crate::error::{Error, Result};
use rayon::prelude::*;

/// Rows per band: small enough to balance two to many threads, large enough that a
/// triangle rarely straddles bands.
const BAND: usize = 16;
/// Frames with fewer pixels are drawn on the calling thread (see [`super::normals::PAR_MIN`]):
/// a 320x180 preview is faster and steadier there, above all on a busy machine.
const PAR_PIXELS: usize = 300_000;

/// One band's work: its index, colour rows, depth rows and triangles.
type BandJob<'a> = (usize, ((&'a mut [u8], &'a mut [f32]), &'a Vec<u32>));

/// A colour and depth buffer.
pub(crate) struct Frame {
    pub width: usize,
    pub height: usize,
    /// RGBA bytes, opaque.
    pub color: Vec<u8>,
    /// Depth key per pixel (larger is nearer); `-inf` where nothing was drawn.
    pub depth: Vec<f32>,
}

/// The wireframe style: colour and line width in (supersampled) pixels.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Wire {
    pub color: Rgb,
    pub width: f32,
}

/// Buffers kept between renders on one thread: allocating and page-faulting megabytes per
/// frame costs more than drawing a small frame.
#[derive(Default)]
pub(crate) struct Buffers {
    color: Vec<u8>,
    depth: Vec<f32>,
    bins: Vec<Vec<u32>>,
}

/// Per-thread scratch: the triangle list and the frame buffers.
#[derive(Default)]
pub(crate) struct Scratch {
    pub tris: Vec<Tri>,
    /// The floor's and shadows' triangles, set up beside `tris`.
    pub floor_tris: Vec<Tri>,
    pub buffers: Buffers,
}

/// Scratch larger than this (bytes) is dropped after use instead of kept.
const KEEP_BYTES: usize = 96 << 20;

thread_local! {
    static SCRATCH: std::cell::Cell<Option<Box<Scratch>>> = const { std::cell::Cell::new(None) };
}

/// Runs `f` with this thread's scratch (a fresh one if it is in use, as in a nested call).
pub(crate) fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut sc = SCRATCH.with(|c| c.take()).unwrap_or_default();
    let r = f(&mut sc);
    let bytes = (sc.tris.capacity() + sc.floor_tris.capacity()) * std::mem::size_of::<Tri>()
        + sc.buffers.color.capacity()
        + sc.buffers.depth.capacity() * 4;
    if bytes <= KEEP_BYTES {
        SCRATCH.with(|c| c.set(Some(sc)));
    }
    r
}

/// `floor` as an integer without a libm call (the default x86-64 target has no SSE4.1
/// rounding instruction). Saturates outside the i32 range.
#[inline]
pub(crate) fn floor_i(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from(x < i as f32)
}

/// `ceil` as an integer, as [`floor_i`].
#[inline]
pub(crate) fn ceil_i(x: f32) -> i32 {
    let i = x as i32;
    i + i32::from(x > i as f32)
}

impl Frame {
    /// Rasterizes `tris` over a vertical `background` gradient (top, bottom), a textured
    /// triangle's colour multiplied per pixel by its texture sampled at the corners' UVs
    /// interpolated across the screen (affine: on a body's small triangles the perspective
    /// error is far below a pixel). With
    /// `keep_color` the colour buffer comes from (and later returns to) `buffers`; without,
    /// it is allocated to be handed over to the image.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        width: usize,
        height: usize,
        background: (Rgb, Rgb),
        tris: &[Tri],
        textures: &[&Texture],
        wire: Option<Wire>,
        buffers: &mut Buffers,
        keep_color: bool,
    ) -> Frame {
        let bands = height.div_ceil(BAND);
        let mut bins = std::mem::take(&mut buffers.bins);
        bins.iter_mut().for_each(Vec::clear);
        bins.resize_with(bands, Vec::new);
        for (i, t) in tris.iter().enumerate() {
            let lo = t.v[0][1].min(t.v[1][1]).min(t.v[2][1]);
            let hi = t.v[0][1].max(t.v[1][1]).max(t.v[2][1]);
            // NaN (empty slots) fails every comparison and is skipped here.
            if !(hi >= 0.0 && lo < height as f32) {
                continue;
            }
            let first = ceil_i(lo - 0.5).max(0) as usize / BAND;
            let last = (floor_i(hi - 0.5).max(0) as usize).min(height - 1) / BAND;
            for bin in &mut bins[first..=last.min(bands - 1)] {
                bin.push(i as u32);
            }
        }
        let n = width * height;
        let mut color = if keep_color {
            let mut c = std::mem::take(&mut buffers.color);
            c.resize(n * 4, 0);
            c
        } else {
            vec![0u8; n * 4]
        };
        let mut depth = std::mem::take(&mut buffers.depth);
        depth.clear();
        depth.resize(n, f32::NEG_INFINITY);
        let band = |(b, ((col, dep), bin)): BandJob| {
            let y0 = b * BAND;
            let rows = dep.len() / width;
            fill_background(col, width, y0, rows, height, background);
            let mut band = Band {
                width,
                y0,
                rows,
                color: col,
                depth: dep,
                textures,
            };
            for &i in bin {
                band.triangle(&tris[i as usize], wire);
            }
        };
        if n >= PAR_PIXELS {
            color
                .par_chunks_mut(BAND * width * 4)
                .zip(depth.par_chunks_mut(BAND * width))
                .zip(bins.par_iter())
                .enumerate()
                .for_each(band);
        } else {
            color
                .chunks_mut(BAND * width * 4)
                .zip(depth.chunks_mut(BAND * width))
                .zip(bins.iter())
                .enumerate()
                .for_each(band);
        }
        buffers.bins = bins;
        Frame {
            width,
            height,
            color,
            depth,
        }
    }

    /// Gives the buffers back for the next frame.
    pub fn recycle(self, buffers: &mut Buffers) {
        buffers.depth = self.depth;
        if self.color.capacity() > 0 {
            buffers.color = self.color;
        }
    }

    /// The largest depth key in the `s` x `s` block of the output pixel (`x`, `y`).
    pub fn key_at(&self, x: i64, y: i64, s: usize) -> f32 {
        let mut k = f32::NEG_INFINITY;
        for dy in 0..s as i64 {
            for dx in 0..s as i64 {
                let (px, py) = (x * s as i64 + dx, y * s as i64 + dy);
                if px >= 0 && py >= 0 && (px as usize) < self.width && (py as usize) < self.height {
                    k = k.max(self.depth[py as usize * self.width + px as usize]);
                }
            }
        }
        k
    }

    /// The colour buffer averaged down by `s` in each direction, as an image.
    pub fn resolve(&mut self, s: usize) -> Result<Image> {
        let (w, h) = (self.width / s, self.height / s);
        let bytes = if s == 1 {
            std::mem::take(&mut self.color)
        } else {
            let mut out = vec![0u8; w * h * 4];
            let src = &self.color;
            let sw = self.width;
            let resolve_row = |(y, row): (usize, &mut [u8])| {
                let norm = 1.0 / (s * s) as f32;
                for x in 0..w {
                    let mut acc = [0u32; 3];
                    for dy in 0..s {
                        let base = ((y * s + dy) * sw + x * s) * 4;
                        for dx in 0..s {
                            let p = base + dx * 4;
                            acc[0] += src[p] as u32;
                            acc[1] += src[p + 1] as u32;
                            acc[2] += src[p + 2] as u32;
                        }
                    }
                    for c in 0..3 {
                        row[x * 4 + c] = (acc[c] as f32 * norm).round() as u8;
                    }
                    row[x * 4 + 3] = 255;
                }
            };
            if w * h * s * s >= PAR_PIXELS {
                out.par_chunks_mut(w * 4).enumerate().for_each(resolve_row);
            } else {
                out.chunks_mut(w * 4).enumerate().for_each(resolve_row);
            }
            out
        };
        let size = tiny_skia::IntSize::from_wh(w as u32, h as u32)
            .ok_or_else(|| Error::invalid("render", "empty image", "give a non-zero size"))?;
        Image::from_vec(bytes, size).ok_or_else(|| {
            Error::invalid(
                "render",
                "the colour buffer does not match the image size",
                "this is a bug in populace; report it",
            )
        })
    }
}

fn fill_background(
    col: &mut [u8],
    width: usize,
    y0: usize,
    rows: usize,
    height: usize,
    (top, bottom): (Rgb, Rgb),
) {
    for r in 0..rows {
        let t = (y0 + r) as f32 / (height.max(2) - 1) as f32;
        let c = top.mix(bottom, t);
        let row = &mut col[r * width * 4..(r + 1) * width * 4];
        row[..4].copy_from_slice(&[c.0, c.1, c.2, 255]);
        // Doubling copies: a handful of memcpy calls per row instead of a store per pixel.
        let mut filled = 4;
        while filled < row.len() {
            let n = filled.min(row.len() - filled);
            row.copy_within(..n, filled);
            filled += n;
        }
    }
}

/// The rows of one band.
struct Band<'a> {
    width: usize,
    y0: usize,
    rows: usize,
    color: &'a mut [u8],
    depth: &'a mut [f32],
    textures: &'a [&'a Texture],
}

impl Band<'_> {
    fn triangle(&mut self, t: &Tri, wire: Option<Wire>) {
        let [a, b, c] = t.v;
        let min_x = a[0].min(b[0]).min(c[0]);
        let max_x = a[0].max(b[0]).max(c[0]);
        let min_y = a[1].min(b[1]).min(c[1]);
        let max_y = a[1].max(b[1]).max(c[1]);
        // Pixels whose centre (i + 0.5) lies inside the box.
        let x0 = ceil_i(min_x - 0.5).max(0) as f32;
        let x1 = floor_i(max_x - 0.5).min(self.width as i32 - 1) as f32;
        let y0 = ceil_i(min_y - 0.5).max(self.y0 as i32) as f32;
        let y1 = floor_i(max_y - 0.5).min((self.y0 + self.rows) as i32 - 1) as f32;
        if !(x0 <= x1 && y0 <= y1) {
            return;
        }
        // Corners relative to the first pixel centre of the box.
        let (ox, oy) = (x0 + 0.5, y0 + 0.5);
        let p = [
            [a[0] - ox, a[1] - oy],
            [b[0] - ox, b[1] - oy],
            [c[0] - ox, c[1] - oy],
        ];
        // Edge i runs from corner i+1 to corner i+2; its function is the doubled area of the
        // sub-triangle opposite corner i, so the three sum to the triangle's doubled area.
        let edge = |i: usize| {
            let (u, v) = (p[(i + 1) % 3], p[(i + 2) % 3]);
            // value at the box origin, step along x, step along y
            (
                (v[0] - u[0]) * (0.0 - u[1]) - (v[1] - u[1]) * (0.0 - u[0]),
                -(v[1] - u[1]),
                v[0] - u[0],
            )
        };
        let area2 =
            (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
        if area2.is_nan() || area2.abs() <= 1e-9 {
            return;
        }
        // Orient every edge function positive inside, whatever the screen winding.
        let sign = area2.signum();
        let inv_area = 1.0 / area2.abs();
        let e = [edge(0), edge(1), edge(2)];
        let e = e.map(|(v, dx, dy)| (v * sign, dx * sign, dy * sign));
        // Wire edge distances: edge i (opposite corner i) is the mesh edge from corner i+1
        // to i+2, which is wire bit (i + 1) % 3.
        let wire = wire.filter(|_| t.wire != 0).map(|w| {
            let mut inv_len = [0f32; 3];
            for (i, l) in inv_len.iter_mut().enumerate() {
                if t.wire & (1 << ((i + 1) % 3)) != 0 {
                    let (u, v) = (p[(i + 1) % 3], p[(i + 2) % 3]);
                    *l = 1.0 / ((v[0] - u[0]).hypot(v[1] - u[1])).max(1e-6);
                }
            }
            (w, inv_len)
        });
        let k = [a[2], b[2], c[2]];
        let cols = t.c.map(|c| c.map(f32::from));
        let texture = (t.tex as usize)
            .checked_sub(1)
            .and_then(|k| self.textures.get(k));
        let w = self.width;
        let (x0i, x1i) = (x0 as usize, x1 as usize);
        let last = x1i - x0i;
        for (row, y) in (y0 as usize..=y1 as usize).enumerate() {
            let fy = row as f32;
            let r = [
                e[0].0 + e[0].2 * fy,
                e[1].0 + e[1].2 * fy,
                e[2].0 + e[2].2 * fy,
            ];
            // The span of this row inside all three edges, widened by a pixel so round-off
            // in the division never drops a pixel the per-pixel test would keep.
            let (mut lo, mut hi) = (0.0f32, last as f32);
            // Narrow boxes (most triangles of a dense mesh) are cheaper to scan whole.
            for j in (0..3).filter(|_| last > 6) {
                let a = e[j].1;
                if a > 0.0 {
                    lo = lo.max(-r[j] / a);
                } else if a < 0.0 {
                    hi = hi.min(r[j] / -a);
                } else if r[j] < 0.0 {
                    hi = -1.0;
                }
            }
            if hi < lo - 1.0 {
                continue;
            }
            let k0 = (floor_i(lo) - 1).max(0) as usize;
            let k1 = ((ceil_i(hi) + 1).max(0) as usize).min(last);
            let base = (y - self.y0) * w;
            for kx in k0..=k1 {
                let fk = kx as f32;
                let w0 = r[0] + e[0].1 * fk;
                let w1 = r[1] + e[1].1 * fk;
                let w2 = r[2] + e[2].1 * fk;
                let x = x0i + kx;
                if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                    let (b0, b1, b2) = (w0 * inv_area, w1 * inv_area, w2 * inv_area);
                    let key = b0 * k[0] + b1 * k[1] + b2 * k[2];
                    let i = base + x;
                    if key > self.depth[i] {
                        self.depth[i] = key;
                        let mut rgb = [0f32; 3];
                        for (ch, v) in rgb.iter_mut().enumerate() {
                            *v = b0 * cols[0][ch] + b1 * cols[1][ch] + b2 * cols[2][ch];
                        }
                        if let Some(tex) = texture {
                            let uv =
                                [0, 1].map(|q| b0 * t.uv[0][q] + b1 * t.uv[1][q] + b2 * t.uv[2][q]);
                            let s = tex.sample(uv);
                            for ch in 0..3 {
                                rgb[ch] *= s[ch] * (1.0 / 255.0);
                            }
                        }
                        if let Some((wire, inv_len)) = &wire {
                            let ws = [w0, w1, w2];
                            let mut d = f32::INFINITY;
                            for j in 0..3 {
                                if inv_len[j] > 0.0 {
                                    d = d.min(ws[j] * inv_len[j]);
                                }
                            }
                            let cover = (wire.width * 0.5 + 0.5 - d).clamp(0.0, 1.0);
                            if cover > 0.0 {
                                let wc = [wire.color.0, wire.color.1, wire.color.2];
                                for ch in 0..3 {
                                    rgb[ch] += (wc[ch] as f32 - rgb[ch]) * cover;
                                }
                            }
                        }
                        let o = i * 4;
                        self.color[o] = rgb[0].clamp(0.0, 255.0) as u8;
                        self.color[o + 1] = rgb[1].clamp(0.0, 255.0) as u8;
                        self.color[o + 2] = rgb[2].clamp(0.0, 255.0) as u8;
                    }
                }
            }
        }
    }
}
