//! The frame every plot shares: layout, nice ticks, grid, tick labels, axis labels, legend,
//! and the tiny-skia strokes and fills the plots draw with.

use super::PlotSpec;
use crate::error::Result;
use crate::render::text::{self, Align};
use crate::render::{Image, Rgb, blank};
use tiny_skia::{FillRule, Paint, PathBuilder, Rect, Stroke, StrokeDash, Transform};

pub(crate) const INK: Rgb = Rgb(30, 30, 30);
const GRID: Rgb = Rgb(225, 225, 228);
const PAPER: Rgb = Rgb::WHITE;

/// A plot area with its data ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Axes {
    /// Plot area in pixels: left, top, right, bottom.
    pub rect: [f32; 4],
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub log_y: bool,
    /// Text size of tick labels.
    pub px: f32,
}

impl Axes {
    pub fn map_x(&self, v: f64) -> f32 {
        let t = (v - self.x.0) / (self.x.1 - self.x.0);
        self.rect[0] + (self.rect[2] - self.rect[0]) * t as f32
    }

    pub fn map_y(&self, v: f64) -> f32 {
        let (v, lo, hi) = if self.log_y {
            (v.log10(), self.y.0.log10(), self.y.1.log10())
        } else {
            (v, self.y.0, self.y.1)
        };
        let t = (v - lo) / (hi - lo);
        self.rect[3] - (self.rect[3] - self.rect[1]) * t as f32
    }
}

/// Tick positions: 1, 2 or 5 times a power of ten, about `target` of them, covering
/// `[lo, hi]`; returns the widened range and the ticks.
pub(crate) fn nice_ticks(lo: f64, hi: f64, target: usize) -> ((f64, f64), Vec<f64>) {
    let (lo, hi) = if (hi - lo).abs() < 1e-12 * lo.abs().max(1.0) {
        let pad = lo.abs().max(1.0) * 0.5;
        (lo - pad, hi + pad)
    } else {
        (lo.min(hi), lo.max(hi))
    };
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).floor();
    let last = (hi / step).ceil();
    let ticks: Vec<f64> = (0..=((last - first) as i64))
        .map(|i| (first + i as f64) * step)
        .collect();
    ((first * step, last * step), ticks)
}

/// Decade ticks of a log axis covering `[lo, hi]` (both positive).
pub(crate) fn log_ticks(lo: f64, hi: f64) -> ((f64, f64), Vec<f64>) {
    let a = lo.log10().floor();
    let mut b = hi.log10().ceil();
    if b <= a {
        b = a + 1.0;
    }
    let ticks = (0..=((b - a) as i64))
        .map(|i| 10f64.powf(a + i as f64))
        .collect();
    ((10f64.powf(a), 10f64.powf(b)), ticks)
}

/// A tick label with as many decimals as the tick step needs.
pub(crate) fn tick_label(v: f64, step: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.0e}");
    }
    let decimals = if step > 0.0 {
        (-(step.log10().floor())).max(0.0) as usize
    } else {
        2
    };
    format!("{v:.decimals$}")
}

/// The label of a decade tick: `1000`, `1`, `0.01`, or `1e-4` beyond those.
pub(crate) fn decade_label(v: f64) -> String {
    let k = v.log10().round() as i32;
    match k {
        0..=4 => format!("1{}", "0".repeat(k as usize)),
        -3..=-1 => format!("0.{}1", "0".repeat((-k - 1) as usize)),
        _ => format!("1e{k}"),
    }
}

/// A number with about four significant digits and no trailing zeros.
pub(crate) fn short_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Text size for a plot of this height.
pub(crate) fn font_px(height: u32) -> f32 {
    (height as f32 / 40.0).clamp(10.0, 24.0)
}

/// The blank plot with title, axis labels, grid, ticks and tick labels drawn.
pub(crate) fn frame(
    spec: &PlotSpec,
    subtitle: &str,
    x_range: (f64, f64),
    y_range: (f64, f64),
    integer_x: bool,
) -> Result<(Image, Axes)> {
    let mut img = blank(spec.width, spec.height, PAPER)?;
    let px = font_px(spec.height);
    let lh = text::line_height(px);
    let (w, h) = (spec.width as f32, spec.height as f32);
    // The x range stays as given (bars and iterations fill the width); its ticks are the
    // round values inside it.
    let (_, mut xt) = nice_ticks(x_range.0, x_range.1, 8);
    let (x0, x1) = if x_range.1 > x_range.0 {
        x_range
    } else {
        (x_range.0 - 0.5, x_range.0 + 0.5)
    };
    let slack = (x1 - x0) * 1e-9;
    xt.retain(|t| *t >= x0 - slack && *t <= x1 + slack && (!integer_x || t.fract() == 0.0));
    let ((y0, y1), yt) = if spec.log_y {
        log_ticks(y_range.0, y_range.1)
    } else {
        nice_ticks(y_range.0, y_range.1, 6)
    };
    let y_step = yt.get(1).zip(yt.first()).map_or(1.0, |(b, a)| b - a);
    let x_step = xt.get(1).zip(xt.first()).map_or(1.0, |(b, a)| b - a);
    let y_labels: Vec<String> = yt
        .iter()
        .map(|v| {
            if spec.log_y {
                decade_label(*v)
            } else {
                tick_label(*v, y_step)
            }
        })
        .collect();
    let label_w = y_labels
        .iter()
        .map(|s| text::text_width(s, px))
        .fold(0.0, f32::max);
    let title_px = px * 1.3;
    let top = text::line_height(title_px) + if subtitle.is_empty() { 0.0 } else { lh } + lh * 0.6;
    let left = lh * 1.6 + label_w + px * 0.8;
    let bottom = h - (lh * 2.6);
    let right = w - px * 1.5;
    let axes = Axes {
        rect: [left, top, right, bottom],
        x: (x0, x1),
        y: (y0, y1),
        log_y: spec.log_y,
        px,
    };
    text::draw_text(
        &mut img,
        &spec.title,
        w * 0.5,
        lh * 0.2,
        title_px,
        INK,
        Align::Center,
    );
    if !subtitle.is_empty() {
        let y = lh * 0.2 + text::line_height(title_px);
        text::draw_text(
            &mut img,
            subtitle,
            w * 0.5,
            y,
            px,
            Rgb(80, 80, 90),
            Align::Center,
        );
    }
    for (t, s) in yt.iter().zip(&y_labels) {
        let y = axes.map_y(*t);
        line(&mut img, &[(left, y), (right, y)], GRID, 1.0);
        line(&mut img, &[(left - px * 0.35, y), (left, y)], INK, 1.0);
        text::draw_text(
            &mut img,
            s,
            left - px * 0.5,
            y - lh * 0.5,
            px,
            INK,
            Align::Right,
        );
    }
    for t in &xt {
        let x = axes.map_x(*t);
        line(&mut img, &[(x, top), (x, bottom)], GRID, 1.0);
        line(&mut img, &[(x, bottom), (x, bottom + px * 0.35)], INK, 1.0);
        let s = tick_label(*t, x_step);
        text::draw_text(&mut img, &s, x, bottom + px * 0.45, px, INK, Align::Center);
    }
    line(
        &mut img,
        &[(left, top), (left, bottom), (right, bottom)],
        INK,
        1.2,
    );
    text::draw_text(
        &mut img,
        &spec.x_label,
        (left + right) * 0.5,
        h - lh * 1.25,
        px,
        INK,
        Align::Center,
    );
    text::draw_text_vertical(
        &mut img,
        &spec.y_label,
        lh * 0.7,
        (top + bottom) * 0.5,
        px,
        INK,
    );
    Ok((img, axes))
}

/// Draws a legend box inside the plot area, in the corner that covers the fewest of the
/// plotted `points` (pixel positions).
pub(crate) fn legend(
    img: &mut Image,
    axes: &Axes,
    entries: &[(String, Rgb)],
    points: &[(f32, f32)],
) {
    if entries.is_empty() {
        return;
    }
    let px = axes.px;
    let lh = text::line_height(px);
    let w = entries
        .iter()
        .map(|(s, _)| text::text_width(s, px))
        .fold(0.0, f32::max)
        + px * 3.2;
    let h = lh * entries.len() as f32 + px * 0.6;
    let [l, t, r, b] = axes.rect;
    let m = px * 0.6;
    let candidates = [
        (r - w - m, t + m),
        (l + m, t + m),
        (r - w - m, b - h - m),
        (l + m, b - h - m),
        (r - w - m, (t + b - h) * 0.5),
        ((l + r - w) * 0.5, t + m),
    ];
    // Points inside the box, counting a margin around it so lines do not graze the text.
    let covered = |(x, y): (f32, f32)| {
        points
            .iter()
            .filter(|(px_, py)| {
                *px_ >= x - m && *px_ <= x + w + m && *py >= y - m && *py <= y + h + m
            })
            .count()
    };
    let (x, y) = candidates
        .iter()
        .copied()
        .min_by_key(|c| covered(*c))
        .unwrap_or(candidates[0]);
    fill_rect(img, x, y, w, h, Rgb::WHITE, 0.88);
    rect_outline(img, x, y, w, h, Rgb(190, 190, 195));
    for (i, (s, c)) in entries.iter().enumerate() {
        let ty = y + px * 0.3 + lh * i as f32;
        let my = ty + lh * 0.5;
        line(img, &[(x + px * 0.4, my), (x + px * 2.0, my)], *c, 2.5);
        text::draw_text(img, s, x + px * 2.5, ty, px, INK, Align::Left);
    }
}

/// Points every `step` pixels along a polyline (for [`legend`] placement).
pub(crate) fn sample_polyline(pts: &[(f32, f32)], step: f32, out: &mut Vec<(f32, f32)>) {
    out.extend(pts.first().copied());
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let n = (len / step.max(1.0)).ceil() as usize;
        for k in 1..=n {
            let t = k as f32 / n as f32;
            out.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
        }
    }
}

fn paint(color: Rgb, alpha: f32) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(color.skia(alpha));
    p.anti_alias = true;
    p
}

/// A polyline.
pub(crate) fn line(img: &mut Image, pts: &[(f32, f32)], color: Rgb, width: f32) {
    stroke(img, pts, color, width, None);
}

/// A dashed polyline.
pub(crate) fn dashed(img: &mut Image, pts: &[(f32, f32)], color: Rgb, width: f32) {
    stroke(
        img,
        pts,
        color,
        width,
        StrokeDash::new(vec![width * 4.0, width * 3.0], 0.0),
    );
}

fn stroke(img: &mut Image, pts: &[(f32, f32)], color: Rgb, width: f32, dash: Option<StrokeDash>) {
    let mut pb = PathBuilder::new();
    for (i, (x, y)) in pts.iter().enumerate() {
        if i == 0 {
            pb.move_to(*x, *y);
        } else {
            pb.line_to(*x, *y);
        }
    }
    let Some(path) = pb.finish() else { return };
    let s = Stroke {
        width,
        dash,
        ..Default::default()
    };
    img.stroke_path(&path, &paint(color, 1.0), &s, Transform::identity(), None);
}

/// A filled rectangle.
pub(crate) fn fill_rect(img: &mut Image, x: f32, y: f32, w: f32, h: f32, color: Rgb, alpha: f32) {
    if let Some(r) = Rect::from_xywh(x, y, w.max(0.5), h.max(0.5)) {
        img.fill_rect(r, &paint(color, alpha), Transform::identity(), None);
    }
}

fn rect_outline(img: &mut Image, x: f32, y: f32, w: f32, h: f32, color: Rgb) {
    line(
        img,
        &[(x, y), (x + w, y), (x + w, y + h), (x, y + h), (x, y)],
        color,
        1.0,
    );
}

/// A filled dot.
pub(crate) fn dot(img: &mut Image, x: f32, y: f32, r: f32, color: Rgb) {
    if let Some(c) = PathBuilder::from_circle(x, y, r) {
        img.fill_path(
            &c,
            &paint(color, 1.0),
            FillRule::Winding,
            Transform::identity(),
            None,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let ((lo, hi), t) = nice_ticks(0.03, 0.97, 5);
        assert_eq!((lo, hi), (0.0, 1.0));
        assert_eq!(t.len(), 6);
        let ((lo, hi), t) = nice_ticks(3.0, 3.0, 5);
        assert!(lo < 3.0 && hi > 3.0 && t.len() >= 2);
        let (r, t) = log_ticks(0.004, 37.0);
        assert_eq!(r, (1e-3, 1e2));
        assert_eq!(t.len(), 6);
        assert_eq!(tick_label(0.25, 0.05), "0.25");
        assert_eq!(tick_label(40.0, 20.0), "40");
        assert_eq!(tick_label(2e-5, 1e-5), "2e-5");
        assert_eq!(decade_label(1e-2), "0.01");
        assert_eq!(decade_label(1000.0), "1000");
        assert_eq!(decade_label(1e-4), "1e-4");
        assert_eq!(short_number(25.0), "25");
        assert_eq!(short_number(0.05020), "0.0502");
        assert_eq!(short_number(96.8324), "96.83");
        assert_eq!(short_number(2.083e-4), "2.083e-4");
    }
}
