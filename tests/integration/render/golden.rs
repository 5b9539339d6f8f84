//! Golden images: renders and plots compared pixel by pixel with committed PNGs.

use super::unit_cube;
use crate::common::{makehuman, root};
use populace::io;
use populace::render::plot::{PlotSpec, plot_curves, plot_energy, plot_scatter, plot_series};
use populace::render::{self, Camera, Image, RenderOptions, View, render_mesh, render_model};
use std::path::PathBuf;

/// A pixel differs when a channel is off by more than this.
const CHANNEL_TOLERANCE: u8 = 3;
/// At most this fraction of pixels may differ (edge pixels where floating-point rounding on
/// another CPU flips a pixel centre in or out of a triangle).
const PIXEL_FRACTION: f64 = 0.002;

fn golden_path(name: &str) -> PathBuf {
    root()
        .join("tests/fixtures/golden")
        .join(format!("{name}.png"))
}

/// Compares `img` with the golden `name`, or writes it with `POPULACE_BLESS=1`.
fn check_golden(name: &str, img: &Image) {
    let path = golden_path(name);
    if std::env::var("POPULACE_BLESS").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        render::save_png(img, &path).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "golden {} unreadable ({e}); create it with POPULACE_BLESS=1",
                path.display()
            )
        })
        .to_rgba8();
    assert_eq!(
        (want.width(), want.height()),
        (img.width(), img.height()),
        "{name}: size differs from the golden"
    );
    let got = img.data();
    let mut bad = 0usize;
    let mut diff = image::RgbaImage::new(want.width(), want.height());
    for (i, (w, d)) in want.pixels().zip(diff.pixels_mut()).enumerate() {
        let g = &got[i * 4..i * 4 + 4];
        let m = (0..4).map(|k| w.0[k].abs_diff(g[k])).max().unwrap();
        if m > CHANNEL_TOLERANCE {
            bad += 1;
            *d = image::Rgba([255, 0, 0, 255]);
        } else {
            *d = image::Rgba([w.0[0] / 3, w.0[1] / 3, w.0[2] / 3, 255]);
        }
    }
    let total = (want.width() * want.height()) as usize;
    if bad as f64 > PIXEL_FRACTION * total as f64 {
        let out = root().join("target/golden-diff");
        std::fs::create_dir_all(&out).unwrap();
        render::save_png(img, out.join(format!("{name}.actual.png"))).unwrap();
        diff.save(out.join(format!("{name}.diff.png"))).unwrap();
        panic!(
            "{name}: {bad} of {total} pixels differ from {} by more than {CHANNEL_TOLERANCE}; \
             see {}; if the change is intended, rerun with POPULACE_BLESS=1",
            path.display(),
            out.display()
        );
    }
}

#[test]
fn golden_unit_cube() {
    let cube = unit_cube();
    let opts = RenderOptions {
        supersample: 2,
        wireframe: true,
        ..RenderOptions::sized(320, 240)
    };
    let cam = Camera::fit(&cube.bounds(), View::ThreeQuarter, opts.aspect());
    check_golden(
        "cube-three-quarter",
        &render_mesh(&cube, &cam, &opts).unwrap(),
    );
    let ortho = Camera::fit_orthographic(&cube.bounds(), View::Front, opts.aspect());
    let plain = RenderOptions {
        floor: populace::render::Floor::Line,
        ..RenderOptions::sized(160, 120)
    };
    check_golden(
        "cube-front-ortho",
        &render_mesh(&cube, &ortho, &plain).unwrap(),
    );
}

#[test]
fn golden_reference_low() {
    let Some(mh) = makehuman() else { return };
    let model = io::load(mh.join("reference-low.glb")).unwrap();
    let opts = RenderOptions {
        supersample: 2,
        landmarks: true,
        contours: true,
        ..RenderOptions::sized(240, 320)
    };
    let cam = Camera::fit(&model.mesh.bounds(), View::Front, opts.aspect());
    check_golden(
        "reference-low-front",
        &render_model(&model, &cam, &opts).unwrap(),
    );
    let walk = model.animated_mesh("walk", 0.25).unwrap();
    let cam = Camera::fit(&walk.bounds(), View::ThreeQuarter, opts.aspect());
    let plain = RenderOptions {
        landmarks: false,
        contours: false,
        ..opts
    };
    check_golden(
        "reference-low-walk",
        &render_mesh(&walk, &cam, &plain).unwrap(),
    );
}

#[test]
fn golden_builtin_reference() {
    // The committed sample reference (samples/reference.glb): no external data needed.
    let model = io::load(root().join("samples/reference.glb")).unwrap();
    let opts = RenderOptions {
        supersample: 2,
        landmarks: true,
        contours: true,
        ..RenderOptions::sized(240, 320)
    };
    let cam = Camera::fit(&model.mesh.bounds(), View::ThreeQuarter, opts.aspect());
    check_golden(
        "builtin-reference",
        &render_model(&model, &cam, &opts).unwrap(),
    );
}

#[test]
fn golden_plots() {
    // Known data: eigenvalues halving, a GA converging, errors shrinking geometrically.
    let eig: Vec<f64> = (0..20).map(|i| 100.0 * 0.7f64.powi(i)).collect();
    let spec = PlotSpec::new("PCA energy", "component", "energy (%)").sized(720, 420);
    check_golden("plot-energy", &plot_energy(&eig, 0.95, &spec).unwrap());
    let best: Vec<f64> = (0..60)
        .map(|i| 1.0 - 0.8 * (-(i as f64) / 12.0).exp())
        .collect();
    let mean: Vec<f64> = best
        .iter()
        .enumerate()
        .map(|(i, b)| b - 0.15 * (-(i as f64) / 30.0).exp() - 0.05)
        .collect();
    let spec = PlotSpec::new("GA best fitness", "iteration", "fitness").sized(720, 420);
    check_golden(
        "plot-ga",
        &plot_series(&spec, &[("best", best), ("mean", mean)]).unwrap(),
    );
    let err: Vec<f64> = (0..40).map(|i| 0.05 * 0.8f64.powi(i) + 2e-4).collect();
    let spec = PlotSpec::new("Fitting error", "iteration", "mean distance (m)")
        .sized(720, 420)
        .log_y();
    check_golden(
        "plot-fit-error",
        &plot_series(&spec, &[("body_003", err)]).unwrap(),
    );
    let k: Vec<f64> = (1..=12).map(|k| k as f64).collect();
    let comp: Vec<f64> = k.iter().map(|k| 100.0 * (1.0 - 0.75f64.powf(*k))).collect();
    let gen_: Vec<f64> = k.iter().map(|k| 30.0 * 0.8f64.powf(*k) + 4.0).collect();
    let spec_: Vec<f64> = k.iter().map(|k| 6.0 + 1.5 * k.ln()).collect();
    let spec = PlotSpec::new("Model quality", "components k", "% / mm").sized(720, 420);
    check_golden(
        "plot-quality",
        &plot_curves(
            &spec,
            &k,
            &[
                ("compactness (%)", comp),
                ("generalization (mm)", gen_),
                ("specificity (mm)", spec_),
            ],
        )
        .unwrap(),
    );
    let stature = [1.52, 1.60, 1.66, 1.71, 1.75, 1.80, 1.86, 1.93];
    let legs = [0.71, 0.74, 0.78, 0.80, 0.83, 0.85, 0.89, 0.93];
    let names = ["b00", "b01", "b02", "b03", "b04", "b05", "b06", "b07"];
    let spec =
        PlotSpec::new("Leg length against stature", "stature (m)", "inseam (m)").sized(720, 420);
    check_golden(
        "plot-scatter",
        &plot_scatter(&spec, &stature, &legs, &names).unwrap(),
    );
}

#[test]
fn halfblocks_of_a_real_render() {
    use populace::render::cells::{CellColor, ColorMode, UPPER_HALF, halfblocks};
    let cube = unit_cube();
    let opts = RenderOptions::sized(80, 48);
    let cam = Camera::fit(&cube.bounds(), View::ThreeQuarter, opts.aspect());
    let img = render_mesh(&cube, &cam, &opts).unwrap();
    let cells = halfblocks(&img, 80, 24, ColorMode::TrueColor);
    assert_eq!(cells.cells.len(), 80 * 24);
    assert!(cells.cells.iter().all(|c| c.ch == UPPER_HALF));
    // One row of cells is two image rows: the cell at the centre holds those pixels.
    let c = cells.get(40, 12).unwrap();
    let p = render::pixel(&img, 40, 24).unwrap();
    assert_eq!(c.fg, CellColor::Rgb(p.0, p.1, p.2));
    let indexed = halfblocks(&img, 40, 12, ColorMode::Ansi256);
    let distinct: std::collections::BTreeSet<_> = indexed
        .cells
        .iter()
        .map(|c| format!("{:?}", c.fg))
        .collect();
    assert!(
        distinct.len() > 5,
        "shading survives the palette: {distinct:?}"
    );
}
