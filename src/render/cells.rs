//! Images as terminal cells: the upper half block `▀` with the top pixel as foreground and
//! the bottom pixel as background, two pixels per cell.
//!
//! Nothing here knows a terminal library: the TUI copies [`Cell`]s into its buffer. A
//! terminal cell is about twice as tall as wide, so an image of `cols` x `2 * rows` pixels
//! shows undistorted in `cols` x `rows` cells.

use super::Image;

/// The upper half block.
pub const UPPER_HALF: char = '\u{2580}';
/// The lower half block.
pub const LOWER_HALF: char = '\u{2584}';
/// The full block.
pub const FULL: char = '\u{2588}';

/// How many colours the terminal shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorMode {
    /// 24-bit colour.
    TrueColor,
    /// The xterm 256-colour palette (the 6x6x6 cube and the grey ramp).
    Ansi256,
    /// No colour: the shape from block characters by brightness.
    None,
}

/// A cell colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellColor {
    /// 24-bit colour.
    Rgb(u8, u8, u8),
    /// An xterm 256-colour index.
    Indexed(u8),
    /// The terminal's default colour.
    Default,
}

/// One terminal cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell {
    /// The character.
    pub ch: char,
    /// Foreground (the top pixel for a half block).
    pub fg: CellColor,
    /// Background (the bottom pixel).
    pub bg: CellColor,
}

/// A grid of cells, row-major.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cells {
    /// Columns.
    pub cols: usize,
    /// Rows.
    pub rows: usize,
    /// `rows * cols` cells.
    pub cells: Vec<Cell>,
}

impl Cells {
    /// The cell at column `x`, row `y`.
    pub fn get(&self, x: usize, y: usize) -> Option<&Cell> {
        (x < self.cols && y < self.rows).then(|| &self.cells[y * self.cols + x])
    }

    /// One row of cells.
    pub fn row(&self, y: usize) -> &[Cell] {
        &self.cells[y * self.cols..(y + 1) * self.cols]
    }
}

/// The image resampled (area average) to `cols` x `2 * rows` pixels, as half-block cells.
/// An empty grid when `cols` or `rows` is 0.
///
/// # Performance
/// O(image pixels + cells); about 1 ms for a 640x480 image into 160x50 cells.
pub fn halfblocks(image: &Image, cols: usize, rows: usize, mode: ColorMode) -> Cells {
    let px = resample(image, cols, rows * 2);
    let mut cells = Vec::with_capacity(cols * rows);
    for y in 0..rows {
        for x in 0..cols {
            let top = px[(2 * y) * cols + x];
            let bottom = px[(2 * y + 1) * cols + x];
            cells.push(cell(top, bottom, mode));
        }
    }
    Cells { cols, rows, cells }
}

fn cell(top: [u8; 3], bottom: [u8; 3], mode: ColorMode) -> Cell {
    match mode {
        ColorMode::TrueColor => Cell {
            ch: UPPER_HALF,
            fg: CellColor::Rgb(top[0], top[1], top[2]),
            bg: CellColor::Rgb(bottom[0], bottom[1], bottom[2]),
        },
        ColorMode::Ansi256 => Cell {
            ch: UPPER_HALF,
            fg: CellColor::Indexed(ansi256(top)),
            bg: CellColor::Indexed(ansi256(bottom)),
        },
        ColorMode::None => {
            let (t, b) = (luma(top) >= 128.0, luma(bottom) >= 128.0);
            Cell {
                ch: match (t, b) {
                    (false, false) => ' ',
                    (true, false) => UPPER_HALF,
                    (false, true) => LOWER_HALF,
                    (true, true) => FULL,
                },
                fg: CellColor::Default,
                bg: CellColor::Default,
            }
        }
    }
}

fn luma(c: [u8; 3]) -> f32 {
    0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32
}

/// The cube levels of the xterm palette.
const LEVELS: [u8; 6] = [0, 95, 135, 175, 215, 255];

/// The nearest xterm 256-colour index (16..=255: the colour cube or the grey ramp; the 16
/// system colours are left out because terminals theme them).
pub fn ansi256(c: [u8; 3]) -> u8 {
    let nearest_level = |v: u8| {
        (0..6)
            .min_by_key(|&i| (LEVELS[i] as i32 - v as i32).abs())
            .unwrap_or(0)
    };
    let (r, g, b) = (
        nearest_level(c[0]),
        nearest_level(c[1]),
        nearest_level(c[2]),
    );
    let cube = [LEVELS[r], LEVELS[g], LEVELS[b]];
    let mean = (c[0] as u32 + c[1] as u32 + c[2] as u32) / 3;
    // Grey ramp 232..=255 is 8, 18, ..., 238.
    let gi = ((mean as i32 - 8 + 5) / 10).clamp(0, 23);
    let gv = (8 + 10 * gi) as u8;
    let dist = |p: [u8; 3]| -> i32 { (0..3).map(|k| (p[k] as i32 - c[k] as i32).pow(2)).sum() };
    if dist([gv; 3]) < dist(cube) {
        232 + gi as u8
    } else {
        16 + 36 * r as u8 + 6 * g as u8 + b as u8
    }
}

/// The RGB of an xterm palette index 16..=255 (system colours 0..=15 map to the cube's
/// nearest equivalents of the standard VGA set).
pub fn ansi256_rgb(i: u8) -> [u8; 3] {
    match i {
        16..=231 => {
            let k = i - 16;
            [
                LEVELS[(k / 36) as usize],
                LEVELS[(k / 6 % 6) as usize],
                LEVELS[(k % 6) as usize],
            ]
        }
        232..=255 => [8 + 10 * (i - 232); 3],
        _ => {
            let hi = if i >= 8 { 255 } else { 128 };
            let b = |bit: u8| if i & bit != 0 { hi } else { 0 };
            [b(1), b(2), b(4)]
        }
    }
}

/// Area-averaged RGB at `w` x `h` (straight, not premultiplied: images here are opaque).
fn resample(image: &Image, w: usize, h: usize) -> Vec<[u8; 3]> {
    let (iw, ih) = (image.width() as usize, image.height() as usize);
    let data = image.data();
    let mut out = vec![[0u8; 3]; w * h];
    if w == 0 || h == 0 || iw == 0 || ih == 0 {
        return out;
    }
    for y in 0..h {
        let (y0, y1) = span(y, h, ih);
        for x in 0..w {
            let (x0, x1) = span(x, w, iw);
            let mut acc = [0u32; 3];
            for sy in y0..y1 {
                for sx in x0..x1 {
                    let o = (sy * iw + sx) * 4;
                    for k in 0..3 {
                        acc[k] += data[o + k] as u32;
                    }
                }
            }
            let n = ((y1 - y0) * (x1 - x0)).max(1) as u32;
            out[y * w + x] = acc.map(|a| ((a + n / 2) / n) as u8);
        }
    }
    out
}

/// Source pixels `[lo, hi)` covered by output pixel `i` of `n` over `src` pixels (never empty).
fn span(i: usize, n: usize, src: usize) -> (usize, usize) {
    let lo = i * src / n;
    let hi = ((i + 1) * src / n).max(lo + 1).min(src);
    (lo.min(src - 1), hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{Rgb, blank};

    fn two_tone() -> Image {
        // Top half red, bottom half blue, 4 x 4.
        let mut img = blank(4, 4, Rgb(0, 0, 255)).unwrap();
        let rect = tiny_skia::Rect::from_xywh(0.0, 0.0, 4.0, 2.0).unwrap();
        let mut p = tiny_skia::Paint::default();
        p.set_color(Rgb(255, 0, 0).skia(1.0));
        img.fill_rect(rect, &p, tiny_skia::Transform::identity(), None);
        img
    }

    #[test]
    fn one_cell_holds_the_top_and_bottom_pixel() {
        let c = halfblocks(&two_tone(), 1, 1, ColorMode::TrueColor);
        assert_eq!((c.cols, c.rows), (1, 1));
        assert_eq!(
            c.get(0, 0),
            Some(&Cell {
                ch: UPPER_HALF,
                fg: CellColor::Rgb(255, 0, 0),
                bg: CellColor::Rgb(0, 0, 255)
            })
        );
        let c = halfblocks(&two_tone(), 4, 2, ColorMode::Ansi256);
        assert_eq!(c.row(0)[3].fg, CellColor::Indexed(196));
        assert_eq!(c.row(1)[0].bg, CellColor::Indexed(21));
        let none = halfblocks(&two_tone(), 2, 1, ColorMode::None);
        // Red and blue are both dark by luma: empty cells.
        assert!(none.cells.iter().all(|c| c.ch == ' '));
        assert!(
            halfblocks(&two_tone(), 0, 3, ColorMode::TrueColor)
                .cells
                .is_empty()
        );
    }

    #[test]
    fn palette_mapping_is_nearest_and_round_trips() {
        for i in 16..=255u8 {
            assert_eq!(ansi256(ansi256_rgb(i)), i, "index {i}");
        }
        assert_eq!(ansi256([0, 0, 0]), 16);
        assert_eq!(ansi256([255, 255, 255]), 231);
        assert_eq!(ansi256([128, 128, 128]), 244);
        assert_eq!(ansi256([250, 10, 10]), 196);
    }

    #[test]
    fn no_colour_mode_draws_shapes() {
        let img = blank(2, 2, Rgb::WHITE).unwrap();
        let c = halfblocks(&img, 1, 1, ColorMode::None);
        assert_eq!(c.cells[0].ch, FULL);
    }
}
