//! Every registered function, called from a script through the real engine, with its results
//! checked in the script and on disk.

use super::{CHECK, ok, run_in, sample_db};
use crate::common::root;
use populace::script;

fn prelude() -> String {
    let (db, _) = sample_db();
    format!(
        "{CHECK}let samples = \"{}\";\nlet db_path = \"{}\";\n",
        root().join("samples").display(),
        db.display()
    )
}

/// The test scripts of this file; every registered function must appear in one of them.
fn scripts() -> [(&'static str, &'static str); 5] {
    [
        ("models", MODELS),
        ("files", FILES),
        ("mapping", MAPPING),
        ("pictures", PICTURES),
        ("pipeline", PIPELINE),
    ]
}

const MODELS: &str = r#"
let r = load_reference(`${samples}/reference.glb`);
check(r.name == "reference", "name");
check(r.vertex_count == 2600 && r.triangle_count == 5196, "counts");
check(r.rigged && r.bones.len() == 23 && r.clips.contains("walk"), "rig");
let b = r.bounds;
check(b.size[1] > 1.5 && b.size[1] < 2.2 && b.min.len() == 3 && b.max[1] > b.min[1], "bounds");
check(r.landmarks.len() == 22 && r.landmarks.head_top[1] > 1.5, "landmarks");
let m = measure(r);
check(m.stature > 150.0 && m.stature < 220.0 && m.waist > 50.0 && m.mass > 30.0, "measure");
check(r.measurements.stature == m.stature, "measurements property");
let e = load(`${samples}/example_003.obj`);
check(e.annotations.weight >= 0.0 && e.annotations.weight <= 1.0, "annotations");
check(!e.rigged, "examples are not rigged");
let p = pose(r, "walk", 0.25);
check(p.vertex_count == r.vertex_count && !p.rigged, "pose");
check(p.bounds.min != r.bounds.min || p.bounds.max != r.bounds.max, "the walk moves the mesh");
let rigged = rig(r, p);
check(rigged.rigged && rigged.bones.len() == 23 && rigged.clips.contains("walk") && rigged.vertex_count == 2600, "rig a body of the reference's topology");
let msg = "";
try { rig(r, e); } catch (err) { msg = err; }
check(msg.contains("not in the reference's topology") && msg.contains("normalize"), msg);
let q = rename(r, "other");
check(q.name == "other" && r.name == "reference", "rename copies");
// Automatic landmarks: the built-in convention, a reference's, one learned from annotated
// examples (models or paths), and the transfer.
let bare = load(`${samples}/example_002.obj`);
let d = detect_landmarks(bare);
check(d.model.landmarks.len() == 22 && d.method == "detected" && d.convention == "MakeHuman reference and its 24 annotated examples", d.convention);
check(d.confidence.len() == 22 && d.height_m > 1.0 && d.height_m < 2.5, `confidences ${d.confidence} ${d.height_m}`);
let conf = d.confidence;
let low = d.low_confidence;
check(low.all(|n| n.starts_with("contour:") || conf[n] < 0.5), `flags ${low}`);
let l = detect_landmarks(bare, #{reference: r, learn_from: [`${samples}/example_003.obj`, load(`${samples}/example_004.obj`)], contour_points: 16});
check(l.convention == "3 bodies: reference, example_003, example_004", l.convention);
check(l.model.landmarks.len() == 22 && l.model.annotations.weight == bare.annotations.weight, "learned, annotations kept");
let both = detect_landmarks([bare, `${samples}/example_005.obj`], #{learn_from: [`${samples}/example_003.obj`]});
check(both.len() == 2 && both[1].model.name == "example_005" && both[0].convention == "example_003", "array form");
let t = detect_landmarks(bare, #{reference: r, transfer: true});
check(t.method == "transferred" && t.model.landmarks.len() == 22, "transfer");
// A model of the reference's own mesh gets its landmarks by vertex index, unless by_shape.
let s = detect_landmarks(p, #{reference: r});
check(s.method == "same topology" && s.convention == "reference (by vertex index)" && s.model.landmarks.len() == 22, `${s.method} ${s.convention}`);
check(detect_landmarks(r, #{reference: r, by_shape: true}).method == "detected", "by_shape");
check(help("load").contains("load(path: string) -> Model"), "help(name)");
check(help().contains("synthesize_y(db: Db, y: array) -> Model"), "help()");
print(`${r}`);
"#;

const FILES: &str = r#"
let objs = files(samples, "obj");
check(objs.len() == 12 && objs[0].ends_with("example_000.obj"), "files");
mkdir("two/deeper");
check(exists("two/deeper") && !exists("nothing.here"), "mkdir, exists");
let e = load(objs[0]);
export(e, "two/e.obj");
export(e, "two/e.glb");
export(e, "two/e.x3d");
check(exists("two/e.landmarks.json"), "sidecar written");
let back = load("two/e.glb");
check(back.vertex_count == e.vertex_count, "round trip");
let all = load_all("two");
check(all.len() == 2, "load_all reads obj and glb, not x3d or json");
write_text("two/notes.csv", "a,b\n1,2\n");
check(read_text("two/notes.csv") == "a,b\n1,2\n", "text round trip");
let db = load_db(db_path);
db.save("two/copy.db");
check(load_db("two/copy.db").components == db.components, "db round trip");
"#;

const MAPPING: &str = r#"
let db = load_db(db_path);
check(db.examples.len() == 12 && db.vertex_count == 2600, "db properties");
let k = db.components;
check(k >= 2 && db.sigma.len() == k && db.eigenvalues.len() >= k, "components");
check(db.energy >= 0.99 && db.energy <= 1.0, "energy");
check(type_of(db.growth_threshold_mm) == "f64", "growth threshold from the analysis quality");
check(db.parameters.contains("stature") && db.parameters.contains("weight"), "parameters");
let y3 = db.coords(3);
check(y3.len() == k && db.coords(db.examples[3]) == y3, "coords by index and name");
let mean = measure_y(db, []);
let s = db.solve(#{stature: mean.stature + 5.0});
check(s.y.len() == k && s.targets.stature.target == mean.stature + 5.0, "solve");
check((s.targets.stature.reached - s.targets.stature.target).abs() < 1.0, "solve reaches");
check(s.pinned.len() == 0 && type_of(s.converged) == "bool" && s.why == (), "nothing pinned unless asked");
let held = db.solve(#{stature: mean.stature + 5.0}, #{pin: ["waist", "hips"]});
check(held.pinned.len() == 2 && (held.pinned.waist.after - held.pinned.waist.before).abs() < 0.3, `pins ${held.pinned}`);
let one = db.solve(#{stature: mean.stature + 5.0}, #{pin: "waist"});
check(one.pinned.len() == 1 && type_of(one.at_bound) == "bool" && one.distance >= 0.0, "a single pin");
let absurd = db.solve(#{stature: 1000.0});
check(!absurd.converged && absurd.at_bound && absurd.why.contains("plausibility bound"), absurd.why);
let s2 = db.solve(#{waist: measure_y(db, y3).waist + 3.0}, #{from: y3, max_steps: 30});
check(s2.targets.waist.reached > measure_y(db, y3).waist + 1.5, "solve from an example");
let body = synthesize(db, #{stature: mean.stature + 5.0});
check(body.rigged && body.clips.contains("walk") && body.name == "body", "synthesize");
check((measure(body).stature - s.targets.stature.reached).abs() < 0.01, "synthesized = solved");
let heavy = synthesize(db, #{weight: 0.9}, "heavy");
let light = synthesize(db, #{weight: 0.1}, "light");
check(measure(heavy).mass > measure(light).mass + 5.0, "the weight annotation");
let z = synthesize_y(db, []);
let y = synthesize_y(db, y3, "ex3");
check(z.vertex_count == 2600 && y.name == "ex3", "synthesize_y");
let ys = sample(db, 5, 11);
check(ys.len() == 5 && ys[0].len() == k && sample(db, 5, 11) == ys && sample(db, 5, 12) != ys, "seeded draws");
let far = sample(db, 4, 11, #{truncate: 1.0, min_distance: 0.5});
for v in far { for i in 0..k { check(v[i].abs() <= db.sigma[i] + 1e-9, "truncated"); } }
let paths = batch_export(db, ys, "batch");
check(paths.len() == 5 && paths[4] == "batch/body_0004.glb" && exists(paths[4]), "batch_export");
let objs = batch_export(db, ys, "batch", #{format: "obj", prefix: "b"});
check(objs[0] == "batch/b_0000.obj" && load(objs[0]).vertex_count == 2600, "batch_export options");
let embedded = batch_export(db, [ys[0]], "batch", #{prefix: "e", images: "embed"});
check(embedded == ["batch/e_0000.glb"] && exists(embedded[0]), "batch_export images");
let msg = "";
try { batch_export(db, [ys[0]], "batch", #{images: "inline"}); } catch (e) { msg = e; }
check(msg.contains("images") && msg.contains("\"inline\" is not an image policy"), msg);
let ss = shape_space(db);
check(ss.rigged && ss.vertex_count == 2600, "shape_space");
let r = db.map_ga("stature", #{population: 30, crossovers: 3, randoms: 3, iterations: 4, example: 2});
check(r.best_fitness.len() == 4 && r.best_fitness[3] <= r.best_fitness[0], "GA fitness never rises");
check(r.parameter == "stature" && r.example == db.examples[2] && r.crosstalk_cm >= 0.0, "GA record");
check(r.measurements.stature.example == r.start, "GA start");
db.save("ga.db");
"#;

const PICTURES: &str = r#"
let db = load_db(db_path);
let body = synthesize_y(db, db.coords(0), "one");
render(body, "front.png");
render(body, "side.png", #{view: "side", width: 120, height: 160, floor: "none", supersample: 1, landmarks: true});
render(body, "walk.png", #{clip: "walk", time: 0.3, width: 100, height: 100, wireframe: true, ortho: true});
sheet([body, synthesize_y(db, db.coords(1), "two")], "sheet.png");
sheet([body], "sheet_small.png", #{width: 300, height: 200, cols: 1, fill: true, view: "back"});
plot_energy(db, "energy.png");
plot_energy(db, "energy_small.png", #{threshold: 0.95, width: 300, height: 200});
plot_series("series.png", "two series", #{a: [3.0, 2.0, 1.5], b: [1, 2, 3]});
plot_series("series_log.png", "log", #{a: [3.0, 2.0, 1.5]}, #{log_y: true, x_label: "step", y_label: "cm"});
"#;

const PIPELINE: &str = r#"
let r = load_reference(`${samples}/reference.glb`);
let n = normalize(r, [`${samples}/example_000.obj`, load(`${samples}/example_001.obj`), `${samples}/example_002.obj`]);
check(n.models.len() == 3 && n.reports.len() == 3 && n.failures.is_empty(), "normalize");
check(n.reports[1].name == "example_001" && n.reports[1].landmark_rms_mm < 5.0, "reports");
check(n.report.contains("example_002"), "report text");
check(n.models[0].vertex_count == r.vertex_count && n.models[0].rigged, "normalized models");
let bare = load(`${samples}/example_004.obj`);
let both = normalize(r, [bare, rename(r, "no_landmarks_here")], #{skip_failures: true});
check(both.models.len() + both.failures.len() == 2, "skip_failures");
let legs = normalize(r, [`${samples}/example_000.obj`], #{legs: "kept"});
check(legs.models.len() == 1 && n.reports[0].pose_surface_rms_mm <= legs.reports[0].pose_surface_rms_mm + 0.001, "legs stretched (the default) fit the surface at least as closely as kept");
let msg = "";
try { normalize(r, [`${samples}/example_000.obj`], #{legs: "long"}); } catch (e) { msg = e; }
check(msg.contains("legs") && msg.contains("stretch-each"), `a bad legs value: ${msg}`);
let db = analyze(n.models, #{energy: 0.9});
check(db.examples == ["example_000", "example_001", "example_002"], "analyze names");
let db2 = analyze(n.models);
check(db2.components >= db.components, "99% keeps at least as many as 90%");
let db3 = analyze(n.models, #{components: 1, draws: 10, seed: 3});
check(db3.components == 1, "an exact count");
let again = load_db(db_path);
let e = again.expansion(n.models[0]);
check(e.mean_mm >= 0.0 && e.coords.len() == again.components && type_of(e.should_grow) == "bool", "expansion");
check(again.expansion(n.models[0], 0.001).should_grow, "a tiny threshold asks to grow");
for i in 0..3 { progress(i + 1, 3); }
"#;

#[test]
fn every_registered_function_is_exercised_here() {
    let docs = script::docs().unwrap();
    let all: String = scripts().iter().map(|(_, s)| *s).collect();
    for d in docs.iter() {
        let name = d.name.rsplit('.').next().unwrap();
        let used = all.contains(&format!("{name}(")) || all.contains(&format!(".{name}"));
        assert!(
            used,
            "{} is registered but no test script calls it",
            d.signature
        );
    }
}

#[test]
fn models() {
    let dir = tempfile::tempdir().unwrap();
    let out = ok(dir.path(), &(prelude() + MODELS));
    assert_eq!(
        out,
        vec!["Model \"reference\" (2600 vertices, 5196 triangles, 23 bones, 22 landmarks)"]
    );
}

#[test]
fn files() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &(prelude() + FILES));
    let x3d = std::fs::read_to_string(dir.path().join("two/e.x3d")).unwrap();
    assert!(x3d.contains("<X3D"));
}

#[test]
fn mapping_and_synthesis() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &(prelude() + MAPPING));
    let db = populace::io::db::Database::load(dir.path().join("ga.db")).unwrap();
    let maps = populace::mapping::store::Mappings::load(&db)
        .unwrap()
        .expect("mappings saved");
    assert_eq!(
        maps.ga["stature"].best_fitness.len(),
        4,
        "the GA run is stored in the saved database"
    );
    let m = populace::io::load(dir.path().join("batch/body_0002.glb")).unwrap();
    assert!(m.rig.is_some() && m.clip("walk").is_some());
}

#[test]
fn pictures() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &(prelude() + PICTURES));
    for (name, w, h) in [
        ("front.png", 960, 1280),
        ("side.png", 120, 160),
        ("walk.png", 100, 100),
        ("sheet.png", 2400, 1600),
        ("sheet_small.png", 300, 200),
        ("energy.png", 900, 560),
        ("energy_small.png", 300, 200),
        ("series.png", 900, 560),
        ("series_log.png", 900, 560),
    ] {
        let img = image::open(dir.path().join(name)).unwrap();
        assert_eq!((img.width(), img.height()), (w, h), "{name}");
    }
}

#[test]
fn pipeline() {
    let dir = tempfile::tempdir().unwrap();
    ok(dir.path(), &(prelude() + PIPELINE));
}

#[test]
fn core_errors_are_catchable_with_the_core_message() {
    let dir = tempfile::tempdir().unwrap();
    let src = prelude()
        + r#"
let msg = "";
try { load("missing.obj"); } catch (e) { msg = e; }
check(msg.contains("missing.obj") && msg.contains("what to do"), msg);
let db = load_db(db_path);
try { db.solve(#{height_of_hat: 3.0}); } catch (e) { msg = e; }
check(msg.contains("height_of_hat") && msg.contains("known: stature"), msg);
try { db.solve(#{stature: 180.0}, #{form: []}); } catch (e) { msg = e; }
check(msg.contains("\"form\"") && msg.contains("known options: from"), msg);
try { synthesize_y(db, [1.0, "x"]); } catch (e) { msg = e; }
check(msg.contains("element 1"), msg);
try { render(load(`${samples}/example_000.obj`), "x.jpg"); } catch (e) { msg = e; }
check(msg.contains(".png"), msg);
try { load_reference(`${samples}/example_000.obj`); } catch (e) { msg = e; }
check(msg.contains("no skeleton"), msg);
try { export(db, "x.obj"); } catch (e) { msg = e; }
check(msg.contains("not a Model"), msg);
try { db.coords(99); } catch (e) { msg = e; }
check(msg.contains("out of range"), msg);
let bare = load(`${samples}/example_000.obj`);
try { detect_landmarks(bare, #{transfer: true}); } catch (e) { msg = e; }
check(msg.contains("rigged reference"), msg);
try { detect_landmarks(bare, #{contour_points: 99}); } catch (e) { msg = e; }
check(msg.contains("12 to 40"), msg);
try { detect_landmarks(bare, #{learn_from: [rename(bare, "x")], refrence: 1}); } catch (e) { msg = e; }
check(msg.contains("\"refrence\"") && msg.contains("known options"), msg);
print("all caught");
"#;
    assert_eq!(ok(dir.path(), &src), vec!["all caught"]);
    // Uncaught, the same error stops the script with its place.
    let e = run_in(dir.path(), "let a = 1;\nlet m = load(\"missing.obj\");\n").unwrap_err();
    assert_eq!((e.line, e.column), (Some(2), Some(9)));
    assert!(e.message.contains("missing.obj"), "{e}");
}
