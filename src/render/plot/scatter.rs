//! Measurement scatter plots: points with their labels and the correlation.

use super::axes::{self, Axes, INK};
use super::{PALETTE, PlotSpec, check_spec, check_values};
use crate::error::{Error, Result};
use crate::render::Image;
use crate::render::text::{self, Align};

/// A scatter of `(x[i], y[i])`, each point with `labels[i]` beside it (pass no labels for
/// none), and `n` and Pearson's r in the subtitle.
///
/// # Errors
/// [`Error::Invalid`] for empty or unequal inputs, labels whose count is neither 0 nor the
/// point count, or non-finite values; [`crate::Error::Limit`] for a bad size.
pub fn plot_scatter<S: AsRef<str>>(
    spec: &PlotSpec,
    x: &[f64],
    y: &[f64],
    labels: &[S],
) -> Result<Image> {
    Ok(draw(spec, x, y, labels)?.0)
}

pub(crate) fn draw<S: AsRef<str>>(
    spec: &PlotSpec,
    x: &[f64],
    y: &[f64],
    labels: &[S],
) -> Result<(Image, Axes)> {
    const WHAT: &str = "scatter plot";
    check_spec(WHAT, spec)?;
    if x.is_empty() || x.len() != y.len() {
        return Err(Error::invalid(
            WHAT,
            format!("{} x values and {} y values", x.len(), y.len()),
            "give one x and one y per point, at least one point",
        ));
    }
    if !labels.is_empty() && labels.len() != x.len() {
        return Err(Error::invalid(
            WHAT,
            format!("{} labels for {} points", labels.len(), x.len()),
            "give one label per point, or none",
        ));
    }
    check_values(WHAT, "x", x, false)?;
    check_values(WHAT, "y", y, spec.log_y)?;
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // Room for the dots at the ends.
        let pad = (hi - lo) * 0.04;
        (lo - pad, hi + pad)
    };
    let (ylo, yhi) = if spec.log_y {
        let lo = y.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    } else {
        range(y)
    };
    let subtitle = match pearson(x, y) {
        Some(r) => format!("n = {}, Pearson r = {r:.3}", x.len()),
        None => format!("n = {}", x.len()),
    };
    let (mut img, ax) = axes::frame(spec, &subtitle, range(x), (ylo, yhi), false)?;
    let c = PALETTE[0];
    let px = ax.px * 0.85;
    let lh = text::line_height(px);
    for i in 0..x.len() {
        let (sx, sy) = (ax.map_x(x[i]), ax.map_y(y[i]));
        axes::dot(&mut img, sx, sy, 4.0, c);
        if let Some(l) = labels.get(i) {
            let l = l.as_ref();
            // Labels go right of the point unless that runs off the plot area.
            let w = text::text_width(l, px);
            let (tx, al) = if sx + 6.0 + w < ax.rect[2] {
                (sx + 6.0, Align::Left)
            } else {
                (sx - 6.0, Align::Right)
            };
            text::draw_text(&mut img, l, tx, sy - lh * 0.5, px, INK, al);
        }
    }
    Ok((img, ax))
}

/// Pearson's correlation, `None` when either variable is constant.
pub(crate) fn pearson(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx).powi(2);
        syy += (b - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::pixel;

    #[test]
    fn points_are_drawn_at_their_coordinates() {
        let x = [1.60, 1.72, 1.85, 1.55, 1.90];
        let y = [0.78, 0.84, 0.95, 0.70, 1.01];
        let names = ["a", "b", "c", "d", "e"];
        let spec = PlotSpec::new("stature vs hips", "stature (m)", "hip girth (m)");
        let (img, ax) = draw(&spec, &x, &y, &names).unwrap();
        for i in 0..5 {
            let p = pixel(&img, ax.map_x(x[i]) as u32, ax.map_y(y[i]) as u32).unwrap();
            assert_eq!(p, PALETTE[0], "point {i}");
        }
        assert!(pearson(&x, &y).unwrap() > 0.95);
        assert!(pearson(&[1.0, 1.0], &[1.0, 2.0]).is_none());
        assert!(plot_scatter(&spec, &x, &y[..3], &names).is_err());
        assert!(plot_scatter(&spec, &x, &y, &names[..2]).is_err());
        assert!(plot_scatter::<&str>(&spec, &x, &y, &[]).is_ok());
    }
}
