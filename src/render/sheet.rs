//! Contact sheets: many models in a grid, each with a label, at one scale.

use super::camera::{Camera, View};
use super::scene::{Layer, render_layers};
use super::text::{self, Align};
use super::{Image, RenderOptions, Rgb, blank, check_size};
use crate::error::{Error, Result};
use crate::geom::{Aabb, Vec3};
use crate::model::Model;
use rayon::prelude::*;

/// One cell of a sheet: what to draw and its caption.
#[derive(Debug, Clone)]
pub struct SheetItem<'a> {
    /// Caption under the cell.
    pub label: String,
    /// The mesh (and overlays) to draw.
    pub layer: Layer<'a>,
}

impl<'a> SheetItem<'a> {
    /// A model captioned with its name.
    pub fn model(model: &'a Model) -> Self {
        SheetItem {
            label: model.name.clone(),
            layer: Layer::from_model(model),
        }
    }
}

/// How a sheet is laid out and drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct SheetOptions {
    /// Sheet width in pixels.
    pub width: u32,
    /// Sheet height in pixels.
    pub height: u32,
    /// Columns (0: chosen from the count and the sheet's shape).
    pub cols: usize,
    /// The viewpoint of every cell.
    pub view: View,
    /// Draw every model at the same scale (heights compare) instead of filling each cell.
    pub same_scale: bool,
    /// Orthographic cameras instead of perspective ones.
    pub orthographic: bool,
    /// The look of each cell (its size is set from the layout).
    pub render: RenderOptions,
}

impl Default for SheetOptions {
    fn default() -> Self {
        SheetOptions {
            width: 2400,
            height: 1600,
            cols: 0,
            view: View::Front,
            same_scale: true,
            orthographic: false,
            render: RenderOptions::default(),
        }
    }
}

const STRIP: Rgb = Rgb(36, 39, 46);
const CAPTION: Rgb = Rgb(230, 232, 236);
/// Pixels between cells.
const GAP: u32 = 2;

/// Columns and rows for `n` cells on a `w` x `h` sheet: cells about 3:4, as a standing body.
pub fn layout(n: usize, w: u32, h: u32, cols: usize) -> (usize, usize) {
    let n = n.max(1);
    let cols = if cols > 0 {
        cols.min(n)
    } else {
        let c = (n as f64 * (w as f64 / h as f64) / 0.75).sqrt().round() as usize;
        c.clamp(1, n)
    };
    (cols, n.div_ceil(cols))
}

/// Renders a contact sheet: the items in a grid, row by row, each captioned.
///
/// # Errors
/// [`Error::Invalid`] for no items; [`crate::Error::Limit`] when the sheet or its cells are
/// too small or too large; errors of [`render_layers`].
///
/// # Performance
/// Cells render in parallel (and each is itself parallel); 12 bodies of 13k vertices on a
/// 2400x1600 sheet take about 40 ms on two cores (see BENCHMARKS.md).
pub fn contact_sheet(items: &[SheetItem], options: &SheetOptions) -> Result<Image> {
    check_size("contact sheet", options.width, options.height)?;
    if items.is_empty() {
        return Err(Error::invalid(
            "contact sheet",
            "no models",
            "give at least one model",
        ));
    }
    let (cols, rows) = layout(items.len(), options.width, options.height, options.cols);
    let (cw, ch) = (options.width / cols as u32, options.height / rows as u32);
    let px = (ch as f32 / 24.0).clamp(10.0, 28.0);
    let strip = (text::line_height(px) * 1.35).ceil() as u32;
    if cw <= GAP + 8 || ch <= strip + GAP + 8 {
        return Err(Error::limit(
            "contact sheet",
            format!(
                "{} models in {cols}x{rows} cells of {cw}x{ch} pixels",
                items.len()
            ),
            "cells of at least 10 pixels plus the caption",
            "give a larger sheet or fewer columns",
        ));
    }
    let render = RenderOptions {
        width: cw - GAP,
        height: ch - strip - GAP,
        ..options.render.clone()
    };
    let aspect = render.aspect();
    let shared = options.same_scale.then(|| common_box(items));
    let fit = |b: &Aabb| {
        if options.orthographic {
            Camera::fit_orthographic(b, options.view, aspect)
        } else {
            Camera::fit(b, options.view, aspect)
        }
    };
    let cells: Vec<Image> = items
        .par_iter()
        .map(|item| {
            let b = item.layer.bounds();
            let camera = match &shared {
                Some(common) if !b.is_empty() => {
                    let mut c = fit(common);
                    c.target += anchor(&b);
                    c
                }
                _ => fit(&b),
            };
            render_layers(std::slice::from_ref(&item.layer), &camera, &render)
        })
        .collect::<Result<_>>()?;
    let mut sheet = blank(options.width, options.height, STRIP)?;
    for (i, (cell, item)) in cells.iter().zip(items).enumerate() {
        let (x0, y0) = ((i % cols) as u32 * cw, (i / cols) as u32 * ch);
        blit(&mut sheet, cell, x0 + GAP / 2, y0 + GAP / 2);
        let caption = fit_caption(&item.label, px, (cw - GAP) as f32);
        let ty = (y0 + ch - strip) as f32 + (strip as f32 - text::line_height(px)) * 0.5;
        text::draw_text(
            &mut sheet,
            &caption,
            (x0 + cw / 2) as f32,
            ty,
            px,
            CAPTION,
            Align::Center,
        );
    }
    Ok(sheet)
}

/// The point of a model's bounds that the shared camera is placed relative to: the centre
/// of its footprint, on the floor.
fn anchor(b: &Aabb) -> Vec3 {
    let c = b.center();
    Vec3::new(c.x, b.min.y, c.z)
}

/// A box holding every item's bounds moved to a common anchor at the origin.
fn common_box(items: &[SheetItem]) -> Aabb {
    let mut out = Aabb::empty();
    for it in items {
        let b = it.layer.bounds();
        if b.is_empty() {
            continue;
        }
        let a = anchor(&b);
        out.grow(&(b.min - a));
        out.grow(&(b.max - a));
    }
    out
}

/// Shortens a caption with an ellipsis until it fits `width` pixels.
fn fit_caption(label: &str, px: f32, width: f32) -> String {
    if text::text_width(label, px) <= width {
        return label.to_string();
    }
    let chars: Vec<char> = label.chars().collect();
    for keep in (1..chars.len()).rev() {
        let s: String = chars[..keep].iter().chain(['\u{2026}'].iter()).collect();
        if text::text_width(&s, px) <= width {
            return s;
        }
    }
    String::new()
}

/// Copies `src` into `dst` at (`x`, `y`), clipped.
pub fn blit(dst: &mut Image, src: &Image, x: u32, y: u32) {
    let (dw, dh) = (dst.width(), dst.height());
    if x >= dw || y >= dh {
        return;
    }
    let w = src.width().min(dw - x) as usize;
    let h = src.height().min(dh - y) as usize;
    let sw = src.width() as usize;
    let s = src.data();
    let d = dst.data_mut();
    for row in 0..h {
        let so = row * sw * 4;
        let dofs = ((y as usize + row) * dw as usize + x as usize) * 4;
        d[dofs..dofs + w * 4].copy_from_slice(&s[so..so + w * 4]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::fixtures::cube;
    use crate::render::{Floor, pixel};

    #[test]
    fn layout_fills_the_sheet() {
        assert_eq!(layout(12, 2400, 1600, 0), (5, 3));
        assert_eq!(layout(12, 2400, 1600, 4), (4, 3));
        assert_eq!(layout(1, 100, 100, 0), (1, 1));
        assert_eq!(layout(3, 100, 100, 10), (3, 1));
    }

    #[test]
    fn sheet_places_every_model_with_a_caption() {
        let small = Model::new("small", cube());
        let mut tall_mesh = cube();
        for p in &mut tall_mesh.positions {
            p.y *= 2.0;
        }
        let tall = Model::new("tall", tall_mesh);
        let items = [SheetItem::model(&small), SheetItem::model(&tall)];
        let opts = SheetOptions {
            width: 400,
            height: 300,
            render: RenderOptions {
                floor: Floor::None,
                background: (Rgb(0, 0, 0), Rgb(0, 0, 0)),
                ..Default::default()
            },
            ..Default::default()
        };
        let img = contact_sheet(&items, &opts).unwrap();
        assert_eq!((img.width(), img.height()), (400, 300));
        // Count lit rows per cell: at one scale the tall cube covers about twice the rows.
        let rows = |x0: u32| {
            (0..300)
                .filter(|&y| (x0..x0 + 200).any(|x| pixel(&img, x, y).unwrap().0 > 60))
                .count()
        };
        let (a, b) = (rows(0), rows(200));
        assert!(b as f64 > 1.6 * a as f64, "small {a} rows, tall {b} rows");
        assert!(contact_sheet(&[], &opts).is_err());
        assert_eq!(
            fit_caption("a very long caption", 12.0, 40.0)
                .chars()
                .last(),
            Some('\u{2026}')
        );
    }
}
