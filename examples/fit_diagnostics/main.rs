//! Where the normalizer's error comes from, on the MakeHuman set (issue #26). A developer's
//! measuring tool, not part of `populace`: `cargo run --release --example fit_diagnostics -- MODE ...`
//! (BENCHMARKS.md, "Normalizer", quotes its figures and commands).
//!
//! - `correspondence REF.glb EXAMPLES_DIR TRUTH_DIR [LANDMARKS_DIR]`: the fitted reference in
//!   each example's pose against the same posed body in the reference's topology
//!   (`TRUTH_DIR/NAME.obj`), after the skeleton fit alone and after the mesh fit, and where the
//!   error sits (per bone, split along the bone's long axis, around it and away from it). With
//!   `LANDMARKS_DIR`, each example takes the landmarks of `LANDMARKS_DIR/NAME.obj`'s sidecar.
//! - `series REF.glb SERIES_DIR [oracle]`: the spread of each body's six normalized poses
//!   around their mean, and each posed one against the unposed p0; `oracle` skips the mesh fit
//!   and unposes the example itself (exact correspondence: needs the reference's topology).
//! - `floor MANIFEST REF.glb SERIES_DIR`: the reference's skin on each body's own MakeHuman
//!   joints with its true rest (p0) as bind shape, posed to pK from every vertex: how closely
//!   linear blend skinning with this rig reproduces the data set's posed bodies.
//! - `rest REF.glb EXAMPLES_DIR TRUTH_DIR SUFFIX`: each normalized body against the same body
//!   in MakeHuman's own rest pose (`TRUTH_DIR/NAME{SUFFIX}.obj`), per bone: a figure the input
//!   does not determine (each body's own rest orientation), reported to see where it moves.
//! - `made-series POSER.glb TRUTH_DIR SUFFIX MANIFEST REF.glb [oracle]`: a pose series made by
//!   posing each truth body with `POSER`'s rig on its own joints (`made.rs`), normalized with
//!   `REF`, and how far each part of a posed result is turned from p0's; `oracle` as for
//!   `series` (`POSER` and `REF` of one topology). `MADE_ONLY=0,4` poses only those angles (see
//!   `made::angles`), `CHEAT=joints|both` gives `REF` the body's own joints (and shape),
//!   `CONVENTION=SUFFIX` makes the copies carry `REF`'s landmarks (`REF`'s topology of the body,
//!   `TRUTH_DIR/NAME{SUFFIX}.obj`, posed alike) and `CONVENTION=detect` the detector's.
//!
//! Settings from the environment (defaults are `FitConfig::default()`'s): `STIFF_END`,
//! `LANDMARK_WEIGHT` (mesh fit), `ROTATION_PENALTY`, `TWIST_PENALTY` (skeleton fit),
//! `REFINE=0`, `SURFACE_WEIGHT`, `REFINE_SWEEPS`, `JOINT=0` (Powell, as `normalize
//! --pose-refit powell`), `GN_ITERATIONS`, `PRIOR`, `PRIOR_AXIAL`, `PRIOR_KNEE`, `STRETCH_LEGS=1`
//! (thighs' and calves' each) or `2` (one a leg) (pose refinement), `BLENDS=0`, `SWEEPS`
//! (floor's fit); `RIGID=1` aligns each series result rigidly to the body's mean first, `RIGID=2`
//! only vertically, `RIGID=3` by a translation only.

mod made;

use anyhow::{Context, Result, bail};
use populace::fit::{self, FitConfig, markers::Marker, pose_solve::LegStretch};
use populace::geom::Vec3;
use populace::job::Job;
use populace::rig::{Pose, Rig};
use populace::{Model, io};
use rayon::prelude::*;
use std::path::Path;

fn env(k: &str, d: f64) -> f64 {
    std::env::var(k)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(d)
}

fn config() -> FitConfig {
    let mut c = FitConfig::default();
    c.mesh.stiffness_end = env("STIFF_END", c.mesh.stiffness_end);
    c.mesh.landmark_weight = env("LANDMARK_WEIGHT", c.mesh.landmark_weight);
    c.skeleton.rotation_penalty = env("ROTATION_PENALTY", c.skeleton.rotation_penalty);
    c.skeleton.twist_penalty = env("TWIST_PENALTY", c.skeleton.twist_penalty);
    c.refine.enabled = env("REFINE", 1.0) > 0.0;
    c.refine.surface_weight = env("SURFACE_WEIGHT", c.refine.surface_weight);
    c.refine.sweeps = env("REFINE_SWEEPS", c.refine.sweeps as f64) as usize;
    c.blends.enabled = env("BLENDS", 1.0) > 0.0;
    c.refine.joint = env("JOINT", if c.refine.joint { 1.0 } else { 0.0 }) > 0.0;
    c.refine.solve.iterations = env("GN_ITERATIONS", c.refine.solve.iterations as f64) as usize;
    c.refine.solve.prior = env("PRIOR", c.refine.solve.prior);
    c.refine.solve.prior_axial = env("PRIOR_AXIAL", c.refine.solve.prior_axial);
    c.refine.solve.prior_knee = env("PRIOR_KNEE", c.refine.solve.prior_knee);
    c.refine.solve.stretch_legs = match std::env::var("STRETCH_LEGS").as_deref() {
        Ok("1") => LegStretch::EachBone,
        Ok("2") => LegStretch::WholeLeg,
        Ok("0") => LegStretch::Kept,
        _ => c.refine.solve.stretch_legs,
    };
    c
}

fn load(p: &Path) -> Result<Model> {
    io::load(p).with_context(|| format!("loading {}", p.display()))
}

/// Mean and 95th percentile.
fn stats(mut d: Vec<f64>) -> (f64, f64) {
    if d.is_empty() {
        return (0.0, 0.0);
    }
    d.sort_by(f64::total_cmp);
    let m = d.iter().sum::<f64>() / d.len() as f64;
    (m, d[(d.len() as f64 * 0.95) as usize])
}

fn dist_mm(a: &[Vec3], b: &[Vec3]) -> Vec<f64> {
    a.iter().zip(b).map(|(a, b)| (a - b).norm() * 1e3).collect()
}

fn main() -> Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    match a.first().map(String::as_str) {
        Some("correspondence") if a.len() >= 4 => correspondence(&a[1..]),
        Some("series") if a.len() >= 3 => series(&a[1..]),
        Some("floor") if a.len() >= 4 => floor(&a[1..]),
        Some("rest") if a.len() >= 5 => rest(&a[1..]),
        Some("made-series") if a.len() >= 6 => made::made_series(&a[1..]),
        _ => bail!(
            "usage: fit_diagnostics correspondence REF EXAMPLES TRUTH [LANDMARKS] | series REF DIR [oracle] | floor MANIFEST REF DIR | rest REF EXAMPLES TRUTH SUFFIX | made-series POSER TRUTH SUFFIX MANIFEST REF"
        ),
    }
}

fn obj_names(dir: &Path) -> Result<Vec<String>> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| {
            let n = e.ok()?.file_name().into_string().ok()?;
            n.strip_suffix(".obj").map(str::to_string)
        })
        .collect();
    v.sort();
    Ok(v)
}

/// Per bone: mean |error| along the bone's long axis (principal axis of its truth vertices),
/// around it and away from it.
fn split(truth: &[Vec3], fitted: &[Vec3], dom: &[Option<u16>], nb: usize) -> Vec<[f64; 3]> {
    let mut out = vec![[0.0; 3]; nb];
    for (b, o) in out.iter_mut().enumerate() {
        let vs: Vec<usize> = (0..truth.len())
            .filter(|&v| dom[v] == Some(b as u16))
            .collect();
        if vs.len() < 4 {
            continue;
        }
        let c = vs.iter().fold(Vec3::zeros(), |a, &v| a + truth[v]) / vs.len() as f64;
        let mut cov = nalgebra::Matrix3::<f64>::zeros();
        for &v in &vs {
            let d = truth[v] - c;
            cov += d * d.transpose();
        }
        let e = cov.symmetric_eigen();
        let ax: Vec3 = e.eigenvectors.column(e.eigenvalues.imax()).into();
        for &v in &vs {
            let err = fitted[v] - truth[v];
            let d = truth[v] - c;
            let r = (d - ax * d.dot(&ax)).normalize();
            let t = ax.cross(&r);
            o[0] += err.dot(&ax).abs() * 1e3 / vs.len() as f64;
            o[1] += err.dot(&t).abs() * 1e3 / vs.len() as f64;
            o[2] += err.dot(&r).abs() * 1e3 / vs.len() as f64;
        }
    }
    out
}

/// One example: name, distances after the skeleton fit and after the mesh fit, per-bone split.
type Row = (String, Vec<f64>, Vec<f64>, Vec<[f64; 3]>);

fn correspondence(a: &[String]) -> Result<()> {
    let reference = load(Path::new(&a[0]))?;
    let (exdir, trdir) = (Path::new(&a[1]), Path::new(&a[2]));
    let lmdir = a.get(3).map(Path::new);
    let cfg = config();
    let rig = reference.require_rig()?;
    let dom = rig.skin.dominant();
    let nb = rig.skeleton.bone_count();
    let rows: Vec<Row> = obj_names(exdir)?
        .par_iter()
        .map(|n| {
            let mut ex = load(&exdir.join(format!("{n}.obj")))?;
            if let Some(d) = lmdir {
                ex.landmarks = load(&d.join(format!("{n}.obj")))?.landmarks;
            }
            let truth = load(&trdir.join(format!("{n}.obj")))?.mesh.positions;
            let pf = fit::fit_pose(&reference, &ex, &cfg, &Job::silent())?;
            let s = pf.similarity;
            let posed: Vec<Vec3> = pf
                .posed
                .iter()
                .map(|p| s.rotation * p + s.translation)
                .collect();
            let nz = fit::normalize(&reference, &ex, &cfg, &Job::silent())?;
            let sp = split(&truth, &nz.fitted, &dom, nb);
            Ok((
                n.clone(),
                dist_mm(&posed, &truth),
                dist_mm(&nz.fitted, &truth),
                sp,
            ))
        })
        .collect::<Result<_>>()?;
    let (mut allp, mut allf) = (Vec::new(), Vec::new());
    let mut per_bone = vec![(0.0, 0usize, [0.0; 3]); nb];
    for (n, dp, df, sp) in &rows {
        let ((pm, pp), (fm, fp)) = (stats(dp.clone()), stats(df.clone()));
        println!("{n}: skeleton fit {pm:.2} (p95 {pp:.1}) mm, mesh fit {fm:.2} (p95 {fp:.1}) mm");
        for (v, d) in df.iter().enumerate() {
            if let Some(b) = dom[v] {
                per_bone[b as usize].0 += d;
                per_bone[b as usize].1 += 1;
            }
        }
        for (b, s) in sp.iter().enumerate() {
            for (acc, x) in per_bone[b].2.iter_mut().zip(s) {
                *acc += x / rows.len() as f64;
            }
        }
        allp.extend(dp);
        allf.extend(df);
    }
    let total: f64 = allf.iter().sum();
    let mut order: Vec<usize> = (0..nb).collect();
    order.sort_by(|&x, &y| per_bone[y].0.total_cmp(&per_bone[x].0));
    for &b in order.iter().take(14) {
        let (s, c, sp) = per_bone[b];
        println!(
            "  {:12} {:5.1}% of the error, mean {:5.1} mm; |along| {:.1} |around| {:.1} |away| {:.1}",
            rig.skeleton.bones()[b].name,
            100.0 * s / total,
            s / c.max(1) as f64,
            sp[0],
            sp[1],
            sp[2]
        );
    }
    let ((pm, pp), (fm, fp)) = (stats(allp), stats(allf));
    println!("all: skeleton fit {pm:.2} (p95 {pp:.1}) mm, mesh fit {fm:.2} (p95 {fp:.1}) mm");
    Ok(())
}

/// One body's normalized poses `rests` (p0 first): every vertex's distance to their mean (mm,
/// added to `per_bone` by `dom`inant bone) and each posed one's to p0's.
fn spread_of(
    rests: &[Vec<Vec3>],
    dom: &[Option<u16>],
    per_bone: &mut [(f64, usize)],
) -> (Vec<f64>, Vec<f64>) {
    let n = rests[0].len();
    let mean_of = |rests: &[Vec<Vec3>]| -> Vec<Vec3> {
        (0..n)
            .map(|v| rests.iter().fold(Vec3::zeros(), |s, r| s + r[v]) / rests.len() as f64)
            .collect()
    };
    let mut mean = mean_of(rests);
    // `RIGID=1`: each result rigidly aligned to the mean first, to see how much of the spread
    // is one rotation of the whole body; `RIGID=2`: moved only vertically (centroid heights
    // made equal: what a perfect vertical anchor would leave); `RIGID=3`: moved only.
    let aligned: Vec<Vec<Vec3>>;
    let rigid = env("RIGID", 0.0);
    let rests = if rigid > 0.0 {
        let cm: Vec3 = mean.iter().sum::<Vec3>() / n as f64;
        aligned = rests
            .iter()
            .map(|r| {
                let c: Vec3 = r.iter().sum::<Vec3>() / n as f64;
                if rigid == 2.0 {
                    let dy = Vec3::new(0.0, cm.y - c.y, 0.0);
                    return r.iter().map(|p| p + dy).collect();
                }
                if rigid == 3.0 {
                    return r.iter().map(|p| p + (cm - c)).collect();
                }
                let s = fit::similarity::fit(r, &mean, &[]).expect("a body");
                r.iter().map(|p| s.rotation * (p - c) + cm).collect()
            })
            .collect();
        mean = mean_of(&aligned);
        &aligned[..]
    } else {
        rests
    };
    let sp: Vec<f64> = rests.iter().flat_map(|r| dist_mm(r, &mean)).collect();
    for (i, d) in sp.iter().enumerate() {
        if let Some(b) = dom[i % n] {
            per_bone[b as usize].0 += d;
            per_bone[b as usize].1 += 1;
        }
    }
    let v0 = rests[1..]
        .iter()
        .flat_map(|r| dist_mm(r, &rests[0]))
        .collect();
    (sp, v0)
}

/// `ex` (in `reference`'s topology) brought to rest with the estimated pose and its own
/// positions as the fit: the exact correspondence instead of the mesh fit.
fn oracle_rest(
    reference: &Model,
    ex: &Model,
    edges: &[(u32, u32)],
    cfg: &FitConfig,
) -> Result<Vec<Vec3>> {
    let pf = fit::fit_pose(reference, ex, cfg, &Job::silent())?;
    let f: Vec<Vec3> = ex
        .mesh
        .positions
        .iter()
        .map(|p| pf.similarity.rigid_inverse(p))
        .collect();
    Ok(fit::to_rest(reference, edges, &pf, &f, cfg, &Job::silent())?.rest)
}

/// The `k` bones holding most of a series' spread (`per_bone`: summed distances and counts,
/// from [`spread_of`]), with their share of `total` and their mean; returns the bones in
/// that order.
fn print_spread_by_bone(rig: &Rig, per_bone: &[(f64, usize)], total: f64, k: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..per_bone.len()).collect();
    order.sort_by(|&x, &y| per_bone[y].0.total_cmp(&per_bone[x].0));
    for &b in order.iter().take(k) {
        let (s, c) = per_bone[b];
        println!(
            "  {:12} {:5.1}% of the spread, mean {:5.2} mm",
            rig.skeleton.bones()[b].name,
            100.0 * s / total,
            s / c.max(1) as f64
        );
    }
    order
}

fn series(a: &[String]) -> Result<()> {
    let reference = load(Path::new(&a[0]))?;
    let dir = Path::new(&a[1]);
    let oracle = a.get(2).is_some_and(|s| s == "oracle");
    let edges = reference.mesh.edges();
    let cfg = config();
    let rig = reference.require_rig()?;
    let dom = rig.skin.dominant();
    let mut per_bone = vec![(0.0, 0usize); rig.skeleton.bone_count()];
    let (mut spread, mut vs0) = (Vec::new(), Vec::new());
    for body in 0..4 {
        let rests: Vec<Vec<Vec3>> = (0..6)
            .into_par_iter()
            .map(|k| {
                let ex = load(&dir.join(format!("body_{body:03}.p{k}.obj")))?;
                if !oracle {
                    return Ok(fit::normalize(&reference, &ex, &cfg, &Job::silent())?.rest);
                }
                if ex.mesh.vertex_count() != reference.mesh.vertex_count() {
                    bail!("oracle needs the series in the reference's topology");
                }
                oracle_rest(&reference, &ex, &edges, &cfg)
            })
            .collect::<Result<_>>()?;
        let (sp, v0) = spread_of(&rests, &dom, &mut per_bone);
        let ((m, p), (m0, p0)) = (stats(sp.clone()), stats(v0.clone()));
        println!(
            "body_{body:03}: spread {m:.2} (p95 {p:.1}) mm, posed vs p0 {m0:.2} (p95 {p0:.1}) mm"
        );
        spread.extend(sp);
        vs0.extend(v0);
    }
    print_spread_by_bone(rig, &per_bone, spread.iter().sum(), 10);
    let ((m, p), (m0, p0)) = (stats(spread), stats(vs0));
    println!("all: spread {m:.2} (p95 {p:.1}) mm, posed vs p0 {m0:.2} (p95 {p0:.1}) mm");
    Ok(())
}

/// `rig` with its bones' heads at body `b`'s own MakeHuman joints (the manifest's
/// `rest_joint_heads_m`), bound there.
fn own_rig(rig: &Rig, b: &serde_json::Value, name: &str) -> Result<Rig> {
    let heads = rig
        .skeleton
        .bones()
        .iter()
        .map(|bone| {
            let v = &b["rest_joint_heads_m"][bone.name.as_str()];
            let c = |i: usize| {
                v[i].as_f64()
                    .with_context(|| format!("{name} {}", bone.name))
            };
            Ok(Vec3::new(c(0)?, c(1)?, c(2)?))
        })
        .collect::<Result<Vec<Vec3>>>()?;
    Ok(Rig::new(
        rig.skeleton.with_heads(&heads)?,
        rig.skin.clone(),
    )?)
}

fn floor(a: &[String]) -> Result<()> {
    let text = std::fs::read_to_string(&a[0]).with_context(|| a[0].clone())?;
    let m: serde_json::Value = serde_json::from_str(&text).with_context(|| a[0].clone())?;
    let reference = load(Path::new(&a[1]))?;
    let dir = Path::new(&a[2]);
    let rig = reference.require_rig()?;
    let mut cfg = config().skeleton;
    cfg.fit_stretch = false;
    cfg.sweeps = env("SWEEPS", 12.0) as usize;
    let (mut res, mut back) = (Vec::new(), Vec::new());
    for body in 0..4 {
        let name = format!("body_{body:03}");
        let b = m["bodies"]
            .as_array()
            .and_then(|v| v.iter().find(|b| b["name"] == name.as_str()))
            .with_context(|| format!("{name} not in the manifest"))?;
        let own = own_rig(rig, b, &name)?;
        let p0 = load(&dir.join(format!("{name}.p0.obj")))?.mesh.positions;
        let rows: Vec<(f64, f64)> = (1..6)
            .into_par_iter()
            .map(|k| {
                let pk = load(&dir.join(format!("{name}.p{k}.obj")))?.mesh.positions;
                let mk: Vec<Marker> = pk
                    .iter()
                    .enumerate()
                    .map(|(v, p)| Marker::vertex(v as u32, *p, 1.0))
                    .collect();
                let init = Pose::rest(&own.skeleton);
                let f = fit::skeleton::fit(&own, &p0, &mk, &init, &cfg, &Job::silent())?;
                let r = stats(dist_mm(&own.deform(&p0, &f.pose), &pk)).0;
                let un = fit::unpose::repose(&own, &pk, &f.pose, &Pose::rest(&own.skeleton));
                Ok((r, stats(dist_mm(&un, &p0)).0))
            })
            .collect::<Result<_>>()?;
        let line: Vec<String> = rows.iter().map(|(r, u)| format!("{r:.2}/{u:.2}")).collect();
        println!(
            "{name} p1..p5 (model residual / unposed vs p0, mm): {}",
            line.join(" ")
        );
        res.extend(rows.iter().map(|r| r.0));
        back.extend(rows.iter().map(|r| r.1));
    }
    println!(
        "all: model residual {:.2} mm, unposed vs p0 {:.2} mm",
        stats(res).0,
        stats(back).0
    );
    Ok(())
}

fn rest(a: &[String]) -> Result<()> {
    let reference = load(Path::new(&a[0]))?;
    let (exdir, trdir, suffix) = (Path::new(&a[1]), Path::new(&a[2]), &a[3]);
    let cfg = config();
    let rig = reference.require_rig()?;
    let dom = rig.skin.dominant();
    let nb = rig.skeleton.bone_count();
    let rows: Vec<Vec<f64>> = obj_names(exdir)?
        .par_iter()
        .map(|n| {
            let ex = load(&exdir.join(format!("{n}.obj")))?;
            let truth = load(&trdir.join(format!("{n}{suffix}.obj")))?
                .mesh
                .positions;
            let nz = fit::normalize(&reference, &ex, &cfg, &Job::silent())?;
            Ok(dist_mm(&nz.rest, &truth))
        })
        .collect::<Result<_>>()?;
    let mut per_bone = vec![(0.0, 0usize); nb];
    for d in &rows {
        for (v, x) in d.iter().enumerate() {
            if let Some(b) = dom[v] {
                per_bone[b as usize].0 += x;
                per_bone[b as usize].1 += 1;
            }
        }
    }
    let mut order: Vec<usize> = (0..nb).collect();
    order.sort_by(|&x, &y| per_bone[y].0.total_cmp(&per_bone[x].0));
    for &b in order.iter().take(10) {
        let (s, c) = per_bone[b];
        println!(
            "  {:12} mean {:5.1} mm over {} vertices",
            rig.skeleton.bones()[b].name,
            s / c.max(1) as f64,
            c / rows.len().max(1)
        );
    }
    let means: Vec<f64> = rows.iter().map(|d| stats(d.clone()).0).collect();
    let (_, p) = stats(rows.concat());
    println!(
        "all: against own rest {:.2} mm (mean of bodies), p95 {p:.1} mm",
        means.iter().sum::<f64>() / means.len().max(1) as f64
    );
    Ok(())
}
