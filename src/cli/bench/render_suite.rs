//! The renderer's hot paths: a 13k-vertex body at preview and full-HD sizes, a 12-model
//! contact sheet, PNG encoding and terminal cells.

use super::{Stats, measure};
use populace::io;
use populace::render::cells::{ColorMode, halfblocks};
use populace::render::sheet::{SheetItem, SheetOptions, contact_sheet};
use populace::render::{Camera, RenderOptions, View, encode_png, render_mesh};
use std::path::Path;

/// CPU time of all threads of this process so far (Linux `/proc/self/task/*/schedstat`),
/// in seconds; `None` elsewhere.
fn cpu_seconds() -> Option<f64> {
    let mut ns = 0u64;
    for e in std::fs::read_dir("/proc/self/task").ok()? {
        let s = std::fs::read_to_string(e.ok()?.path().join("schedstat")).ok()?;
        ns += s.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(ns as f64 * 1e-9)
}

/// [`measure`], adding the CPU time per run (all threads) to `extra`: on a shared machine
/// the wall time includes waiting for other processes, the CPU time does not.
fn timed<T>(case: &str, repeats: usize, extra: serde_json::Value, f: impl FnMut() -> T) -> Stats {
    let before = cpu_seconds();
    let mut st = measure(case, repeats, f);
    let mut extra = match extra {
        serde_json::Value::Object(m) => m,
        _ => serde_json::Map::new(),
    };
    if let (Some(a), Some(b)) = (before, cpu_seconds()) {
        // measure() runs one warm-up plus the timed runs.
        let per = (b - a) / (st.runs + 1) as f64;
        extra.insert(
            "cpu_ms".into(),
            serde_json::json!((per * 1e4).round() / 10.0),
        );
    }
    st.extra = serde_json::Value::Object(extra);
    st
}

/// Renders `reference.glb` (13,380 vertices) at 320x180 and 1920x1080, and a 2400x1600 sheet
/// of `examples/body_000..011.obj`.
pub fn run(data: &Path, repeats: usize) -> anyhow::Result<Vec<Stats>> {
    let model = io::load(data.join("reference.glb"))?;
    let mesh = &model.mesh;
    let mut out = Vec::new();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let info = serde_json::json!({
        "vertices": mesh.vertex_count(),
        "triangles": mesh.triangle_count(),
        "threads": rayon::current_num_threads(),
    });
    let posed: Vec<populace::Mesh> = (0..8)
        .map(|i| model.animated_mesh("walk", i as f64 / 8.0))
        .collect::<Result<_, _>>()?;
    for (w, h, ss) in [(320, 180, 1), (1920, 1080, 1), (1920, 1080, 2)] {
        let opts = RenderOptions {
            supersample: ss,
            ..RenderOptions::sized(w, h)
        };
        let cam = Camera::fit(&mesh.bounds(), View::ThreeQuarter, opts.aspect());
        let label = if ss == 1 {
            format!("render body {w}x{h} (shadow floor), same mesh")
        } else {
            format!("render body {w}x{h}, {ss}x{ss} supersampled")
        };
        out.push(timed(&label, repeats, info.clone(), || {
            render_mesh(mesh, &cam, &opts).expect("renders")
        }));
        if ss == 1 {
            // Every frame a mesh not seen before (the walk at 8 times, more than the normals
            // cache holds): the first frame of a new body, normals included.
            let mut k = 0;
            out.push(timed(
                &format!("render body {w}x{h}, new mesh every frame"),
                repeats,
                serde_json::Value::Null,
                || {
                    k = (k + 1) % posed.len();
                    render_mesh(&posed[k], &cam, &opts).expect("renders")
                },
            ));
            out.push(timed(
                &format!("render body {w}x{h}, 1 thread"),
                repeats,
                serde_json::Value::Null,
                || one.install(|| render_mesh(mesh, &cam, &opts).expect("renders")),
            ));
        }
    }
    let models = (0..12)
        .map(|i| io::load(data.join(format!("examples/body_{i:03}.obj"))))
        .collect::<Result<Vec<_>, _>>()?;
    let items: Vec<SheetItem> = models.iter().map(SheetItem::model).collect();
    for ss in [1, 2] {
        let opts = SheetOptions {
            render: RenderOptions {
                supersample: ss,
                ..RenderOptions::default()
            },
            ..SheetOptions::default()
        };
        let label = format!("contact sheet 12 bodies 2400x1600, supersample {ss}");
        let extra = serde_json::json!({ "vertices_each": models[0].mesh.vertex_count() });
        out.push(timed(&label, repeats.div_ceil(2), extra, || {
            contact_sheet(&items, &opts).expect("sheet renders")
        }));
    }
    let opts = RenderOptions::sized(1920, 1080);
    let cam = Camera::fit(&mesh.bounds(), View::Front, opts.aspect());
    let img = render_mesh(mesh, &cam, &opts)?;
    out.push(timed(
        "encode PNG 1920x1080",
        repeats.div_ceil(4),
        serde_json::Value::Null,
        || encode_png(&img).expect("encodes"),
    ));
    let small = render_mesh(mesh, &cam, &RenderOptions::sized(640, 480))?;
    out.push(timed(
        "half-block cells 640x480 -> 160x50, 256 colours",
        repeats,
        serde_json::Value::Null,
        || halfblocks(&small, 160, 50, ColorMode::Ansi256),
    ));
    Ok(out)
}
