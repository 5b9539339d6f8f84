//! Text on images: axes, ticks, labels, sheet captions.
//!
//! Glyphs come from the bundled DejaVu Sans Mono (`assets/fonts`, Bitstream Vera licence in
//! `assets/fonts/LICENSE-DejaVu.txt`), rasterized by fontdue and cached per character and size.

use super::{Image, Rgb};
use fontdue::{Font, FontSettings, Metrics};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSansMono.ttf");

/// Horizontal placement of text relative to the given x.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Align {
    /// x is the left edge.
    Left,
    /// x is the centre.
    Center,
    /// x is the right edge.
    Right,
}

type Glyph = Arc<(Metrics, Vec<u8>)>;

struct Face {
    font: Font,
    cache: Mutex<HashMap<(char, u32), Glyph>>,
}

fn face() -> &'static Face {
    static FACE: OnceLock<Face> = OnceLock::new();
    FACE.get_or_init(|| Face {
        // The bundled font is part of the binary and known to parse; a failure here is a
        // broken build, caught by the tests.
        font: Font::from_bytes(FONT_BYTES, FontSettings::default())
            .unwrap_or_else(|e| panic!("the bundled DejaVu Sans Mono does not parse: {e}")),
        cache: Mutex::new(HashMap::new()),
    })
}

fn glyph(c: char, px: f32) -> Glyph {
    let f = face();
    let key = (c, px.to_bits());
    if let Some(g) = f.cache.lock().ok().and_then(|m| m.get(&key).cloned()) {
        return g;
    }
    let g = Arc::new(f.font.rasterize(c, px));
    if let Ok(mut m) = f.cache.lock() {
        if m.len() > 4096 {
            m.clear();
        }
        m.insert(key, g.clone());
    }
    g
}

/// Ascent (above the baseline) and full line height of text at `px` pixels.
pub fn line_metrics(px: f32) -> (f32, f32) {
    match face().font.horizontal_line_metrics(px) {
        Some(m) => (m.ascent, m.ascent - m.descent),
        None => (px * 0.8, px * 1.2),
    }
}

/// Height of one line of text at `px` pixels.
pub fn line_height(px: f32) -> f32 {
    line_metrics(px).1
}

/// Width of `text` at `px` pixels.
pub fn text_width(text: &str, px: f32) -> f32 {
    text.chars()
        .map(|c| face().font.metrics(c, px).advance_width)
        .sum()
}

/// The coverage mask of `text` (width x height, row-major, 0..=255).
fn mask(text: &str, px: f32) -> (usize, usize, Vec<u8>) {
    let (ascent, height) = line_metrics(px);
    let w = text_width(text, px).ceil() as usize + 2;
    let h = height.ceil() as usize + 1;
    let mut m = vec![0u8; w * h];
    let mut pen = 1.0f32;
    for c in text.chars() {
        let g = glyph(c, px);
        let (met, bits) = (&g.0, &g.1);
        let left = (pen + met.xmin as f32).round() as i64;
        let top = (ascent - met.height as f32 - met.ymin as f32).round() as i64;
        for gy in 0..met.height {
            for gx in 0..met.width {
                let (x, y) = (left + gx as i64, top + gy as i64);
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    let d = &mut m[y as usize * w + x as usize];
                    *d = (*d).max(bits[gy * met.width + gx]);
                }
            }
        }
        pen += met.advance_width;
    }
    (w, h, m)
}

/// Blends `color` at coverage `a` (0..=255) into the premultiplied pixel at byte `o`.
#[inline]
fn blend(data: &mut [u8], o: usize, color: Rgb, a: u8) {
    let a = a as u32;
    let inv = 255 - a;
    let mix = |src: u8, dst: u8| ((src as u32 * a + dst as u32 * inv + 127) / 255) as u8;
    data[o] = mix(color.0, data[o]);
    data[o + 1] = mix(color.1, data[o + 1]);
    data[o + 2] = mix(color.2, data[o + 2]);
    data[o + 3] = mix(255, data[o + 3]);
}

/// Draws one line of `text` at `px` pixels, `y` being the top of the line.
pub fn draw_text(img: &mut Image, text: &str, x: f32, y: f32, px: f32, color: Rgb, align: Align) {
    if text.is_empty() || px.is_nan() || px <= 0.0 {
        return;
    }
    let (w, h, m) = mask(text, px);
    let left = match align {
        Align::Left => x,
        Align::Center => x - w as f32 * 0.5,
        Align::Right => x - w as f32,
    }
    .round() as i64;
    let top = y.round() as i64;
    let (iw, ih) = (img.width() as i64, img.height() as i64);
    let data = img.data_mut();
    for my in 0..h {
        for mx in 0..w {
            let a = m[my * w + mx];
            let (px_, py) = (left + mx as i64, top + my as i64);
            if a > 0 && px_ >= 0 && py >= 0 && px_ < iw && py < ih {
                blend(data, ((py * iw + px_) * 4) as usize, color, a);
            }
        }
    }
}

/// Draws `text` turned 90° counter-clockwise (reading upwards), centred on (`cx`, `cy`).
pub fn draw_text_vertical(img: &mut Image, text: &str, cx: f32, cy: f32, px: f32, color: Rgb) {
    if text.is_empty() || px.is_nan() || px <= 0.0 {
        return;
    }
    let (w, h, m) = mask(text, px);
    // Mask pixel (mx, my) goes to (left + my, top + w - 1 - mx).
    let left = (cx - h as f32 * 0.5).round() as i64;
    let top = (cy - w as f32 * 0.5).round() as i64;
    let (iw, ih) = (img.width() as i64, img.height() as i64);
    let data = img.data_mut();
    for my in 0..h {
        for mx in 0..w {
            let a = m[my * w + mx];
            let (px_, py) = (left + my as i64, top + (w - 1 - mx) as i64);
            if a > 0 && px_ >= 0 && py >= 0 && px_ < iw && py < ih {
                blend(data, ((py * iw + px_) * 4) as usize, color, a);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{blank, pixel};

    fn inked(img: &Image, x0: u32, y0: u32, x1: u32, y1: u32) -> usize {
        let mut n = 0;
        for y in y0..y1 {
            for x in x0..x1 {
                if pixel(img, x, y).unwrap().0 < 128 {
                    n += 1;
                }
            }
        }
        n
    }

    #[test]
    fn text_inks_its_box_and_nothing_else() {
        let mut img = blank(200, 60, Rgb::WHITE).unwrap();
        let w = text_width("Energy 95%", 16.0);
        assert!(w > 60.0 && w < 120.0, "{w}");
        draw_text(
            &mut img,
            "Energy 95%",
            10.0,
            10.0,
            16.0,
            Rgb::BLACK,
            Align::Left,
        );
        let h = line_height(16.0).ceil() as u32;
        assert!(inked(&img, 10, 10, 10 + w.ceil() as u32 + 2, 10 + h) > 60);
        assert_eq!(inked(&img, 0, 0, 200, 9), 0);
        assert_eq!(inked(&img, 140, 0, 200, 60), 0);
        assert_eq!(inked(&img, 0, 10 + h + 1, 200, 60), 0);
    }

    #[test]
    fn alignment_and_vertical_text() {
        let mut img = blank(100, 100, Rgb::WHITE).unwrap();
        draw_text(&mut img, "k", 50.0, 40.0, 14.0, Rgb::BLACK, Align::Right);
        assert!(inked(&img, 40, 40, 51, 60) > 5);
        assert_eq!(inked(&img, 51, 0, 100, 100), 0);
        let mut v = blank(40, 120, Rgb::WHITE).unwrap();
        draw_text_vertical(&mut v, "error (mm)", 20.0, 60.0, 14.0, Rgb::BLACK);
        // Upright text is wider than tall; turned, the ink spans the height.
        assert!(inked(&v, 0, 20, 40, 40) > 0 && inked(&v, 0, 80, 40, 100) > 0);
        assert_eq!(inked(&v, 0, 0, 40, 10), 0);
    }
}
