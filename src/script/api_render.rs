//! Pictures: renders, contact sheets, plots.

use super::context::Ctx;
use super::convert::{self, Opts, ScriptResult, core, invalid};
use super::registry::Api;
use super::types::{ScriptDb, ScriptModel};
use crate::render::sheet::{SheetItem, SheetOptions, contact_sheet};
use crate::render::{self, Camera, Floor, Layer, RenderOptions, View, plot};
use rhai::{Array, Map};
use std::path::PathBuf;
use std::sync::Arc;

/// The PNG path of a picture, inside the jail.
fn png(c: &Ctx, path: &str) -> ScriptResult<PathBuf> {
    let p = c.path(path)?;
    if p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        Ok(p)
    } else {
        Err(invalid(
            format!("output {path:?}"),
            "is not a .png file",
            "name the picture OUT.png",
        ))
    }
}

/// Look options shared by `render` and `sheet`.
fn look(o: &mut Opts, width: u32, height: u32) -> ScriptResult<(RenderOptions, View, bool)> {
    let view = match o.string("view")? {
        None => View::Front,
        Some(v) => View::parse(&v).ok_or_else(|| {
            invalid(
                format!("view {v:?}"),
                "is unknown",
                "use \"front\", \"side\", \"three-quarter\" or \"back\"",
            )
        })?,
    };
    let floor = match o.string("floor")?.as_deref() {
        None | Some("shadow") => Floor::Shadow,
        Some("line") => Floor::Line,
        Some("none") => Floor::None,
        Some(f) => {
            return Err(invalid(
                format!("floor {f:?}"),
                "is unknown",
                "use \"shadow\", \"line\" or \"none\"",
            ));
        }
    };
    let d = RenderOptions::default();
    let opts = RenderOptions {
        width,
        height,
        supersample: o.usize("supersample")?.map_or(2, |s| s as u32),
        wireframe: o.bool("wireframe")?.unwrap_or(false),
        landmarks: o.bool("landmarks")?.unwrap_or(false),
        contours: o.bool("contours")?.unwrap_or(false),
        floor,
        ..d
    };
    let ortho = o.bool("ortho")?.unwrap_or(false);
    Ok((opts, view, ortho))
}

fn size(o: &mut Opts, w: u32, h: u32) -> ScriptResult<(u32, u32)> {
    let w = o
        .usize("width")?
        .map_or(w, |v| v.min(u32::MAX as usize) as u32);
    let h = o
        .usize("height")?
        .map_or(h, |v| v.min(u32::MAX as usize) as u32);
    Ok((w, h))
}

fn render_one(c: &Ctx, m: &ScriptModel, path: &str, opts: &Map) -> ScriptResult<()> {
    c.check()?;
    let out = png(c, path)?;
    let mut o = Opts::new(opts, "render");
    let (w, h) = size(&mut o, 960, 1280)?;
    let (ropts, view, ortho) = look(&mut o, w, h)?;
    let clip = o.string("clip")?;
    let time = o.f64("time")?.unwrap_or(0.0);
    o.finish()?;
    core(ropts.check())?;
    let model = &m.model;
    let posed;
    let layer = match &clip {
        Some(clip) => {
            posed = core(model.animated_mesh(clip, time))?;
            match &model.landmarks {
                Some(l) => Layer::annotated(&posed, l),
                None => Layer::new(&posed),
            }
        }
        None => Layer::from_model(model),
    };
    let b = layer.bounds();
    let cam = if ortho {
        Camera::fit_orthographic(&b, view, ropts.aspect())
    } else {
        Camera::fit(&b, view, ropts.aspect())
    };
    let img = core(render::render_layers(
        std::slice::from_ref(&layer),
        &cam,
        &ropts,
    ))?;
    core(render::save_png(&img, out))
}

fn sheet(c: &Ctx, models: &Array, path: &str, opts: &Map) -> ScriptResult<()> {
    c.check()?;
    let out = png(c, path)?;
    let mut o = Opts::new(opts, "sheet");
    let (w, h) = size(&mut o, 2400, 1600)?;
    let cols = o.usize("cols")?.unwrap_or(0);
    let fill = o.bool("fill")?.unwrap_or(false);
    let (ropts, view, ortho) = look(&mut o, 1, 1)?;
    o.finish()?;
    let ms: Vec<ScriptModel> = models
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.clone().try_cast::<ScriptModel>().ok_or_else(|| {
                invalid(
                    format!("sheet element {i}"),
                    format!("is {}, not a Model", v.type_name()),
                    "pass an array of models",
                )
            })
        })
        .collect::<ScriptResult<_>>()?;
    let items: Vec<SheetItem> = ms.iter().map(|m| SheetItem::model(&m.model)).collect();
    let sopts = SheetOptions {
        width: w,
        height: h,
        cols,
        view,
        same_scale: !fill,
        orthographic: ortho,
        render: ropts,
    };
    let img = core(contact_sheet(&items, &sopts))?;
    core(render::save_png(&img, out))
}

fn plot_energy(c: &Ctx, db: &ScriptDb, path: &str, opts: &Map) -> ScriptResult<()> {
    let out = png(c, path)?;
    let mut o = Opts::new(opts, "plot_energy");
    let p = db.db().pca();
    let threshold = o
        .f64("threshold")?
        .unwrap_or_else(|| match p.selection().rule {
            crate::pca::Rule::Energy { threshold } => threshold,
            _ => 0.99,
        });
    let (w, h) = size(&mut o, 900, 560)?;
    o.finish()?;
    let spec = plot::PlotSpec::new(
        "Eigenvalues and cumulative energy",
        "component",
        "share of variance",
    )
    .sized(w, h);
    core(render::save_png(
        &core(plot::plot_energy(p.eigenvalues(), threshold, &spec))?,
        out,
    ))
}

fn plot_series(c: &Ctx, path: &str, title: &str, series: &Map, opts: &Map) -> ScriptResult<()> {
    let out = png(c, path)?;
    let mut o = Opts::new(opts, "plot_series");
    let x_label = o.string("x_label")?.unwrap_or_else(|| "iteration".into());
    let y_label = o.string("y_label")?.unwrap_or_default();
    let log = o.bool("log_y")?.unwrap_or(false);
    let (w, h) = size(&mut o, 900, 560)?;
    o.finish()?;
    let s: Vec<(String, Vec<f64>)> = series
        .iter()
        .map(|(k, v)| {
            let a = v.clone().into_array().map_err(|_| {
                invalid(
                    format!("plot_series {k:?}"),
                    "is not an array",
                    "give each series as an array of numbers",
                )
            })?;
            Ok((
                k.to_string(),
                convert::floats(&a, &format!("plot_series {k:?}"))?,
            ))
        })
        .collect::<ScriptResult<_>>()?;
    let mut spec = plot::PlotSpec::new(title, x_label, y_label).sized(w, h);
    if log {
        spec = spec.log_y();
    }
    core(render::save_png(&core(plot::plot_series(&spec, &s))?, out))
}

/// Registers the picture functions.
pub fn register(api: &mut Api, ctx: &Arc<Ctx>) {
    api.section("Pictures");
    let c = ctx.clone();
    api.func(
        "render",
        ["model", "path", "options"],
        "Renders a model to a PNG. Options: `view` (\"front\", \"side\", \"three-quarter\", \"back\"), `width` (960), `height` (1280), `wireframe`, `landmarks`, `contours`, `ortho`, `floor` (\"shadow\", \"line\", \"none\"), `supersample` (2), `clip` and `time` (pose by a clip first).",
        move |m: ScriptModel, p: &str, o: Map| render_one(&c, &m, p, &o),
    );
    let c = ctx.clone();
    api.func(
        "render",
        ["model", "path"],
        "`render` from the front at 960x1280.",
        move |m: ScriptModel, p: &str| render_one(&c, &m, p, &Map::new()),
    );
    let c = ctx.clone();
    api.func(
        "sheet",
        ["models", "path", "options"],
        "A labelled contact sheet of many models, one scale for all. Options: `width` (2400), `height` (1600), `cols`, `fill` (each model fills its cell), and those of `render` but `clip`.",
        move |m: Array, p: &str, o: Map| sheet(&c, &m, p, &o),
    );
    let c = ctx.clone();
    api.func(
        "sheet",
        ["models", "path"],
        "`sheet` with default options.",
        move |m: Array, p: &str| sheet(&c, &m, p, &Map::new()),
    );
    let c = ctx.clone();
    api.func(
        "plot_energy",
        ["db", "path", "options"],
        "The eigenvalue bars, the cumulative energy and the threshold line as a PNG. Options: `threshold` (the database's), `width`, `height`.",
        move |d: ScriptDb, p: &str, o: Map| plot_energy(&c, &d, p, &o),
    );
    let c = ctx.clone();
    api.func(
        "plot_energy",
        ["db", "path"],
        "`plot_energy` with default options.",
        move |d: ScriptDb, p: &str| plot_energy(&c, &d, p, &Map::new()),
    );
    let c = ctx.clone();
    api.func(
        "plot_series",
        ["path", "title", "series", "options"],
        "Line plot of named series over their index, e.g. `#{\"best fitness\": r.best_fitness}`. Options: `x_label` (\"iteration\"), `y_label`, `log_y`, `width`, `height`.",
        move |p: &str, t: &str, s: Map, o: Map| plot_series(&c, p, t, &s, &o),
    );
    let c = ctx.clone();
    api.func(
        "plot_series",
        ["path", "title", "series"],
        "`plot_series` with default options.",
        move |p: &str, t: &str, s: Map| plot_series(&c, p, t, &s, &Map::new()),
    );
}
