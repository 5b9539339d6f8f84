//! Closest-point queries: tree build and query throughput, on the peers' exact mesh and points
//! (`bench_closest.py --dump DIR`) and on a MakeHuman body with the low reference as queries.

use super::{Stats, measure};
use populace::bvh::{Bvh, triangle::closest_on_triangle};
use populace::geom::Vec3;
use populace::{Error, Location, Mesh, io};
use std::path::{Path, PathBuf};

/// Queries checked against brute force in each case (the rest are only timed).
const CHECKED: usize = 500;

/// The cases: `mesh` with `queries` (the peers' dump) when given, then the body case from
/// `data` (skipped with a note on stderr when the MakeHuman set is absent and a mesh is given).
pub fn run(
    data: &Path,
    mesh: Option<&Path>,
    queries: Option<&Path>,
    repeats: usize,
) -> anyhow::Result<Vec<Stats>> {
    let mut out = Vec::new();
    if let Some(mesh_path) = mesh {
        let q = match queries {
            Some(q) => q.to_path_buf(),
            None => queries_beside(mesh_path)?,
        };
        let m = io::load(mesh_path)?.mesh;
        let pts = read_xyz(&q)?;
        let name = file_name(mesh_path);
        out.extend(cases(&name, &m, &pts, &file_name(&q), repeats)?);
    }
    let body = data.join("examples/body_000.obj");
    let reference = data.join("reference-low.glb");
    if body.exists() && reference.exists() {
        let m = io::load(&body)?.mesh;
        let pts = io::load(&reference)?.mesh.positions;
        out.extend(cases(
            "body_000.obj",
            &m,
            &pts,
            "reference-low.glb vertices",
            repeats,
        )?);
    } else if mesh.is_some() {
        eprintln!(
            "note: {} not found: the body case is skipped (--data names the MakeHuman folder)",
            body.display()
        );
    } else {
        return Err(Error::io(
            &body,
            std::io::Error::new(std::io::ErrorKind::NotFound, "MakeHuman body not found"),
        )
        .into());
    }
    Ok(out)
}

/// Build, then queries on all threads and on one, for one mesh and point set.
fn cases(
    name: &str,
    mesh: &Mesh,
    pts: &[Vec3],
    qname: &str,
    repeats: usize,
) -> anyhow::Result<Vec<Stats>> {
    let (nv, nf, nq) = (mesh.vertex_count(), mesh.triangles.len(), pts.len());
    let bvh = Bvh::from_mesh(mesh)?;
    let mut build = measure_loaded(
        &format!("build tree: {name} ({nv} v, {nf} tris)"),
        repeats,
        || Bvh::from_mesh(mesh).expect("built once above"),
    );
    add(
        &mut build.extra,
        serde_json::json!({
            "nodes": bvh.node_count(),
            "depth": bvh.depth(),
        }),
    );
    let hits = bvh.closest_many(pts);
    let d: Vec<f64> = hits.iter().map(|h| h.distance()).collect();
    let mean = d.iter().sum::<f64>() / d.len().max(1) as f64;
    let max_err = brute_error(mesh, pts, &hits);
    let threads = rayon::current_num_threads();
    let mut all = measure_loaded(
        &format!("closest: {nq} x {qname}, {threads} threads"),
        repeats,
        || bvh.closest_many(pts),
    );
    add(
        &mut all.extra,
        serde_json::json!({
            "queries_per_s": (nq as f64 / all.median_s).round(),
            "threads": threads,
            "mean_dist": mean,
            "max_abs_dist_err_vs_brute": max_err,
            "checked": CHECKED.min(nq),
        }),
    );
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let mut single = measure_loaded(
        &format!("closest: {nq} x {qname}, 1 thread"),
        repeats,
        || one.install(|| bvh.closest_many(pts)),
    );
    add(
        &mut single.extra,
        serde_json::json!({
            "queries_per_s": (nq as f64 / single.median_s).round(),
            "us_per_query": single.median_s / nq.max(1) as f64 * 1e6,
        }),
    );
    Ok(vec![build, all, single])
}

/// Machine-wide busy CPU time and this process's CPU time (seconds), from `/proc`, to report
/// how busy other processes kept the cores during a case (the machine is shared; the Python
/// peers' `timeit` reports the same figure as `foreign_load`). `None` off Linux.
fn cpu_times() -> Option<(f64, f64)> {
    // USER_HZ is 100 on every Linux this runs on.
    let tick = 0.01;
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let f: Vec<f64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // user nice system idle iowait irq softirq
    let busy = (f.first()? + f.get(1)? + f.get(2)? + f.get(5)? + f.get(6)?) * tick;
    let me = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) start at `state`; utime and stime
    // are the 14th and 15th fields overall.
    let rest: Vec<&str> = me.rsplit_once(')')?.1.split_whitespace().collect();
    let own = (rest.get(11)?.parse::<f64>().ok()? + rest.get(12)?.parse::<f64>().ok()?) * tick;
    Some((busy, own))
}

/// Times a case like [`measure`] and adds `foreign_load`: the mean number of cores other
/// processes kept busy meanwhile (0 on a quiet machine), so a disturbed figure shows as such.
fn measure_loaded<T>(case: &str, repeats: usize, f: impl FnMut() -> T) -> Stats {
    let t0 = std::time::Instant::now();
    let c0 = cpu_times();
    let mut st = measure(case, repeats, f);
    let wall = t0.elapsed().as_secs_f64();
    if let (Some((b0, o0)), Some((b1, o1))) = (c0, cpu_times()) {
        let foreign = ((b1 - b0) - (o1 - o0)).max(0.0) / wall.max(1e-9);
        st.extra = serde_json::json!({ "foreign_load": (foreign * 100.0).round() / 100.0 });
    }
    st
}

/// Adds the entries of `more` to the JSON object `extra`.
fn add(extra: &mut serde_json::Value, more: serde_json::Value) {
    match (extra.as_object_mut(), more) {
        (Some(e), serde_json::Value::Object(m)) => e.extend(m),
        (_, more) => *extra = more,
    }
}

/// Largest |tree distance - brute-force distance| over the first [`CHECKED`] queries.
fn brute_error(mesh: &Mesh, pts: &[Vec3], hits: &[populace::bvh::Hit]) -> f64 {
    pts.iter()
        .zip(hits)
        .take(CHECKED)
        .map(|(p, h)| {
            let brute = mesh
                .triangles
                .iter()
                .map(|t| {
                    let [a, b, c] = t.map(|i| &mesh.positions[i as usize]);
                    (p - closest_on_triangle(p, a, b, c).0).norm_squared()
                })
                .fold(f64::INFINITY, f64::min);
            (h.distance() - brute.sqrt()).abs()
        })
        .fold(0.0, f64::max)
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(|| p.display().to_string(), |n| n.to_string_lossy().into())
}

/// The query file `bench_closest.py --dump` writes beside `MESH.obj`: `MESH-N.xyz`.
fn queries_beside(mesh: &Path) -> anyhow::Result<PathBuf> {
    let stem = mesh.file_stem().map(|s| s.to_string_lossy().into_owned());
    let dir = mesh.parent().unwrap_or(Path::new("."));
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "xyz")
                && stem.as_ref().is_some_and(|s| {
                    p.file_stem()
                        .is_some_and(|f| f.to_string_lossy().starts_with(&format!("{s}-")))
                })
        })
        .collect();
    found.sort();
    match found.as_slice() {
        [one] => Ok(one.clone()),
        [] => Err(Error::format(
            mesh,
            Location::File,
            "no query file MESH-N.xyz beside the mesh",
            "pass --queries FILE.xyz (one point a line), or write both with bench_closest.py --dump DIR",
        )
        .into()),
        many => Err(Error::format(
            mesh,
            Location::File,
            format!("{} query files beside the mesh", many.len()),
            "choose one with --queries FILE.xyz",
        )
        .into()),
    }
}

/// Points, one `x y z` a line (numpy `savetxt`); blank lines and `#` comments are skipped.
fn read_xyz(path: &Path) -> anyhow::Result<Vec<Vec3>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut pts = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = line
            .split_whitespace()
            .map(str::parse)
            .collect::<Result<_, _>>()
            .ok()
            .filter(|v: &Vec<f64>| v.len() == 3 && v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                Error::format(
                    path,
                    Location::Line(i + 1),
                    format!("expected three finite numbers, found {line:?}"),
                    "write one point a line as `x y z`",
                )
            })?;
        pts.push(Vec3::new(v[0], v[1], v[2]));
    }
    if pts.is_empty() {
        return Err(Error::format(
            path,
            Location::File,
            "no points",
            "write one point a line as `x y z`",
        )
        .into());
    }
    Ok(pts)
}
