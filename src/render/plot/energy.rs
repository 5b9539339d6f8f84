//! The PCA energy plot: per-component energy bars, the cumulative curve, the threshold line
//! and the number of components kept.

use super::axes::{self, Axes, INK};
use super::{PlotSpec, check_spec, check_values};
use crate::error::{Error, Result};
use crate::pca::{PcaModel, Rule};
use crate::render::text::{self, Align};
use crate::render::{Image, Rgb};

const KEPT: Rgb = Rgb(31, 119, 180);
const DROPPED: Rgb = Rgb(174, 199, 232);
const CURVE: Rgb = Rgb(255, 127, 14);
const THRESHOLD: Rgb = Rgb(214, 39, 40);

/// The number of leading components whose cumulative share of the total energy reaches
/// `threshold` (a fraction in (0, 1]), with the eigenvalues in decreasing order.
///
/// # Errors
/// [`Error::Invalid`] for no eigenvalues, non-finite ones, a total of zero, or a threshold
/// outside (0, 1].
pub fn kept_components(eigenvalues: &[f64], threshold: f64) -> Result<usize> {
    Ok(shares(eigenvalues, threshold)?.2)
}

/// Shares, cumulative shares and the kept count. Small negative eigenvalues (round-off of a
/// rank-deficient covariance) count as zero.
fn shares(eigenvalues: &[f64], threshold: f64) -> Result<(Vec<f64>, Vec<f64>, usize)> {
    const WHAT: &str = "energy plot";
    if eigenvalues.is_empty() {
        return Err(Error::invalid(
            WHAT,
            "no eigenvalues",
            "run the analysis first",
        ));
    }
    check_values(WHAT, "the eigenvalues", eigenvalues, false)?;
    if !(threshold > 0.0 && threshold <= 1.0) {
        return Err(Error::invalid(
            WHAT,
            format!("energy threshold {threshold}"),
            "give the threshold as a fraction in (0, 1], e.g. 0.95",
        ));
    }
    let total: f64 = eigenvalues.iter().map(|v| v.max(0.0)).sum();
    if total.is_nan() || total <= 0.0 {
        return Err(Error::invalid(
            WHAT,
            "the eigenvalues sum to zero: the examples do not vary",
            "analyze at least two different examples",
        ));
    }
    let share: Vec<f64> = eigenvalues.iter().map(|v| v.max(0.0) / total).collect();
    let mut acc = 0.0;
    let cumulative: Vec<f64> = share
        .iter()
        .map(|s| {
            acc += s;
            acc
        })
        .collect();
    // A tiny tolerance so a threshold of exactly 1.0 is met despite round-off.
    let kept = cumulative
        .iter()
        .position(|c| *c >= threshold - 1e-12)
        .map_or(share.len(), |i| i + 1);
    Ok((share, cumulative, kept))
}

/// The energy plot: a bar per component (its share of the total energy, in %), the
/// cumulative curve, the threshold as a dashed line, and the kept components highlighted
/// and counted in the subtitle. `spec.log_y` is ignored (shares are plotted on 0-100%).
///
/// # Errors
/// As [`kept_components`], and [`crate::Error::Limit`] for a bad size.
pub fn plot_energy(eigenvalues: &[f64], threshold: f64, spec: &PlotSpec) -> Result<Image> {
    Ok(draw(eigenvalues, threshold, spec)?.0)
}

pub(crate) fn draw(eigenvalues: &[f64], threshold: f64, spec: &PlotSpec) -> Result<(Image, Axes)> {
    let kept = shares(eigenvalues, threshold)?.2;
    draw_cut(eigenvalues, kept, Some(threshold), "", spec)
}

/// The energy plot of what a fitted model kept, by the rule it was fitted with: the
/// m-method's eigenvalues and threshold; for the standardized rule, the standardized
/// eigenvalues and its threshold; for a per-component minimum or a fixed count, the raw
/// eigenvalues with no threshold line. The kept count is the model's (after any cap).
///
/// # Errors
/// As [`plot_energy`].
pub fn plot_selection(model: &PcaModel, spec: &PlotSpec) -> Result<Image> {
    let (values, kept, threshold, note) = cut_of(model);
    Ok(draw_cut(values, kept, threshold, &note, spec)?.0)
}

/// What [`plot_selection`] draws: the eigenvalues, the kept count, the threshold line and
/// the subtitle's note.
fn cut_of(model: &PcaModel) -> (&[f64], usize, Option<f64>, String) {
    let sel = model.selection();
    let cap = sel
        .cap
        .filter(|c| *c < sel.by_rule)
        .map_or(String::new(), |c| format!(", capped at {c}"));
    let (values, threshold, note) = match sel.rule {
        Rule::Energy { threshold } => (model.eigenvalues(), Some(threshold), cap),
        Rule::Standardized { threshold } => match model.standardized_eigenvalues() {
            Some(s) => (s, Some(threshold), format!(", standardized data{cap}")),
            None => (
                model.eigenvalues(),
                None,
                format!(", standardized rule{cap}"),
            ),
        },
        Rule::MinStd { mm } => (
            model.eigenvalues(),
            None,
            format!(", each with sigma >= {mm} mm per vertex{cap}"),
        ),
        Rule::Count { count } => (model.eigenvalues(), None, format!(", {count} asked{cap}")),
    };
    (values, model.kept(), threshold, note)
}

/// The plot with `kept` components highlighted, `threshold` drawn when given, and `note`
/// after the subtitle's count.
fn draw_cut(
    eigenvalues: &[f64],
    kept: usize,
    threshold: Option<f64>,
    note: &str,
    spec: &PlotSpec,
) -> Result<(Image, Axes)> {
    check_spec("energy plot", spec)?;
    let (share, cumulative, _) = shares(eigenvalues, threshold.unwrap_or(1.0))?;
    let n = share.len();
    let kept = kept.clamp(1, n);
    let subtitle = match threshold {
        Some(t) => format!(
            "{kept} of {n} components keep {:.1}% of the energy (threshold {:.1}%{note})",
            cumulative[kept - 1] * 100.0,
            t * 100.0
        ),
        None => format!(
            "{kept} of {n} components keep {:.1}% of the energy{note}",
            cumulative[kept - 1] * 100.0
        ),
    };
    let spec = PlotSpec {
        log_y: false,
        ..spec.clone()
    };
    let (mut img, ax) = axes::frame(&spec, &subtitle, (0.5, n as f64 + 0.5), (0.0, 100.0), true)?;
    let slot = ax.map_x(1.0) - ax.map_x(0.0);
    let bar_w = (slot * 0.8).max(1.0);
    for (i, s) in share.iter().enumerate() {
        let x = ax.map_x(i as f64 + 1.0);
        let top = ax.map_y(s * 100.0);
        let colour = if i < kept { KEPT } else { DROPPED };
        axes::fill_rect(
            &mut img,
            x - bar_w * 0.5,
            top,
            bar_w,
            ax.rect[3] - top,
            colour,
            1.0,
        );
    }
    if let Some(t) = threshold {
        let ty = ax.map_y(t * 100.0);
        axes::dashed(
            &mut img,
            &[(ax.rect[0], ty), (ax.rect[2], ty)],
            THRESHOLD,
            1.6,
        );
    }
    // The cut between kept and dropped components.
    let kx = ax.map_x(kept as f64 + 0.5);
    axes::dashed(&mut img, &[(kx, ax.rect[1]), (kx, ax.rect[3])], INK, 1.0);
    // The count goes right of the cut, between the tallest dropped bar and the threshold
    // (the cumulative curve is above the threshold there); with nothing dropped, left of it.
    let px = ax.px;
    let label = format!("k = {kept}");
    let tallest_dropped = share[kept..].iter().copied().fold(0.0, f64::max) * 100.0;
    // Without a threshold line, the label sits halfway up to the curve's plateau.
    let over = threshold.unwrap_or(cumulative[kept - 1]) * 100.0;
    let ly = ax.map_y((tallest_dropped + over) * 0.5) - text::line_height(px) * 0.5;
    let fits_right = kept < n && kx + text::text_width(&label, px) + px < ax.rect[2];
    let (lx, al) = if fits_right {
        (kx + px * 0.4, Align::Left)
    } else {
        (kx - px * 0.4, Align::Right)
    };
    text::draw_text(&mut img, &label, lx, ly, px, INK, al);
    let pts: Vec<(f32, f32)> = cumulative
        .iter()
        .enumerate()
        .map(|(i, c)| (ax.map_x(i as f64 + 1.0), ax.map_y(c * 100.0)))
        .collect();
    axes::line(&mut img, &pts, CURVE, 2.0);
    if n <= 80 {
        for (x, y) in &pts {
            axes::dot(&mut img, *x, *y, 2.5, CURVE);
        }
    }
    let mut drawn = Vec::new();
    axes::sample_polyline(&pts, 4.0, &mut drawn);
    // The count's label is covered area too, so the legend does not hide it.
    let (w, h) = (text::text_width(&label, px), text::line_height(px));
    let x0 = if fits_right { lx } else { lx - w };
    for f in [0.0, 0.5, 1.0] {
        let y = ly + h * f;
        axes::sample_polyline(&[(x0, y), (x0 + w, y)], 4.0, &mut drawn);
    }
    for (i, s) in share.iter().enumerate() {
        // Bars count as covered area too.
        let x = ax.map_x(i as f64 + 1.0);
        axes::sample_polyline(
            &[(x, ax.rect[3]), (x, ax.map_y(s * 100.0))],
            4.0,
            &mut drawn,
        );
    }
    let mut entries = vec![
        ("energy per component (%)".to_string(), KEPT),
        ("cumulative energy (%)".to_string(), CURVE),
    ];
    if let Some(t) = threshold {
        entries.push((format!("threshold {:.1}%", t * 100.0), THRESHOLD));
    }
    axes::legend(&mut img, &ax, &entries, &drawn);
    Ok((img, ax))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::pixel;

    #[test]
    fn kept_count_is_the_first_to_reach_the_threshold() {
        let e = [50.0, 30.0, 15.0, 5.0];
        assert_eq!(kept_components(&e, 0.5).unwrap(), 1);
        assert_eq!(kept_components(&e, 0.8).unwrap(), 2);
        assert_eq!(kept_components(&e, 0.81).unwrap(), 3);
        assert_eq!(kept_components(&e, 1.0).unwrap(), 4);
        assert_eq!(kept_components(&[1.0, -1e-15], 1.0).unwrap(), 1);
        assert!(kept_components(&[], 0.9).is_err());
        assert!(kept_components(&e, 0.0).is_err());
        assert!(kept_components(&[0.0, 0.0], 0.9).is_err());
        assert!(kept_components(&[1.0, f64::NAN], 0.9).is_err());
    }

    #[test]
    fn a_model_is_plotted_by_the_rule_it_was_fitted_with() {
        use crate::job::Job;
        use crate::pca::{DataMatrix, Pca, PcaConfig};
        // Six examples of 8 pseudo-random values: five eigenvalues of similar size, so every
        // bar is tall enough to sample.
        let mut s = 7u64;
        let x: Vec<f64> = (0..6 * 8)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect();
        let data = DataMatrix::from_column_major(8, 6, x).unwrap();
        let fit = |rule| {
            let cfg = PcaConfig {
                rule,
                max_components: None,
                alternatives: true,
            };
            Pca::fit_matrix(&data, &cfg, &Job::silent()).unwrap()
        };
        let m = fit(Rule::Count { count: 3 });
        let (values, kept, threshold, note) = cut_of(&m);
        assert_eq!((values, kept, threshold), (m.eigenvalues(), 3, None));
        assert!(note.contains("3 asked"), "{note}");
        let spec = PlotSpec::new("PCA energy", "component", "energy (%)");
        let (img, ax) = draw_cut(values, kept, threshold, &note, &spec).unwrap();
        let total: f64 = values.iter().sum();
        let at = |k: usize| {
            let y = values[k - 1] / total * 50.0;
            pixel(&img, ax.map_x(k as f64) as u32, ax.map_y(y) as u32).unwrap()
        };
        assert_eq!((at(3), at(4)), (KEPT, DROPPED));
        let s = fit(Rule::Standardized { threshold: 0.9 });
        let (values, kept, threshold, _) = cut_of(&s);
        assert_eq!(values, s.standardized_eigenvalues().unwrap());
        assert_eq!((kept, threshold), (s.kept(), Some(0.9)));
        assert_eq!(kept, kept_components(values, 0.9).unwrap());
        let e = fit(Rule::Energy { threshold: 0.99 });
        assert_eq!(
            cut_of(&e).1,
            kept_components(e.eigenvalues(), 0.99).unwrap()
        );
    }

    #[test]
    fn bars_curve_and_threshold_land_where_the_data_says() {
        let e = [40.0, 25.0, 15.0, 10.0, 6.0, 4.0];
        let spec = PlotSpec::new("PCA energy", "component", "energy (%)");
        let (img, ax) = draw(&e, 0.9, &spec).unwrap();
        assert_eq!((img.width(), img.height()), (900, 560));
        // Bar 1 (40%) is filled in the kept colour at 20%, bar 6 (4%) in the dropped colour.
        let at = |x: f64, y: f64| pixel(&img, ax.map_x(x) as u32, ax.map_y(y) as u32).unwrap();
        assert_eq!(at(1.0, 20.0), KEPT);
        assert_eq!(at(6.0, 2.0), DROPPED);
        // Above bar 1's top there is no bar.
        assert_ne!(at(1.0, 45.0), KEPT);
        // The cumulative curve passes through 65% at component 2.
        let x = ax.map_x(2.0) as u32;
        let y = ax.map_y(65.0) as i64;
        let near_curve = (-2..=2).any(|d| {
            let p = pixel(&img, x, (y + d) as u32).unwrap();
            p.0 > 200 && p.1 > 90 && p.1 < 170 && p.2 < 90
        });
        assert!(near_curve, "the curve is drawn at (2, 65%)");
        // The threshold line at 90%: red pixels on its row between the bars.
        let ty = ax.map_y(90.0) as i64;
        let red = (ax.rect[0] as u32..ax.rect[2] as u32).any(|x| {
            (-1..=1).any(|d| {
                let p = pixel(&img, x, (ty + d) as u32).unwrap();
                p.0 > 180 && p.1 < 90 && p.2 < 90
            })
        });
        assert!(red, "the threshold line is drawn at 90%");
    }
}
