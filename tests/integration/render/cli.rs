//! `populace render` and `populace sheet` as a user runs them.

use super::unit_cube;
use crate::common::{makehuman, populace, text};
use std::path::Path;

fn png_size(p: &Path) -> (u32, u32) {
    let img = image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    (img.width(), img.height())
}

/// Distinct colours in a PNG: a shaded render has many, a blank one few.
fn colours(p: &Path) -> usize {
    let img = image::open(p).unwrap().to_rgb8();
    let set: std::collections::HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    set.len()
}

fn cube_obj(dir: &Path) -> std::path::PathBuf {
    let p = dir.join("cube.obj");
    std::fs::write(&p, populace::io::obj::to_string(&unit_cube(), "cube")).unwrap();
    p
}

#[test]
fn render_and_turntable_of_a_cube() {
    let dir = tempfile::tempdir().unwrap();
    cube_obj(dir.path());
    let o = populace(
        dir.path(),
        &[
            "render",
            "cube.obj",
            "out.png",
            "--size",
            "160x120",
            "--wireframe",
        ],
    );
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert!(so.contains("out.png"), "{so}");
    assert_eq!(png_size(&dir.path().join("out.png")), (160, 120));
    assert!(colours(&dir.path().join("out.png")) > 50);
    let o = populace(
        dir.path(),
        &[
            "render",
            "cube.obj",
            "tt.png",
            "--size",
            "64x64",
            "--turntable",
            "4",
            "--supersample",
            "1",
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    for i in 0..4 {
        assert_eq!(
            png_size(&dir.path().join(format!("tt_{i:03}.png"))),
            (64, 64)
        );
    }
    assert!(!dir.path().join("tt.png").exists());
    // Frames differ: the cube turns.
    let a = std::fs::read(dir.path().join("tt_000.png")).unwrap();
    let b = std::fs::read(dir.path().join("tt_001.png")).unwrap();
    assert_ne!(a, b);
}

#[test]
fn bad_render_input_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    cube_obj(dir.path());
    for (args, needle) in [
        (vec!["render", "cube.obj", "out.jpg"], "out.jpg"),
        (vec!["render", "missing.obj", "out.png"], "missing.obj"),
        (
            vec!["render", "cube.obj", "out.png", "--size", "0x10"],
            "0x10",
        ),
        (
            vec!["render", "cube.obj", "out.png", "--size", "big"],
            "WIDTHxHEIGHT",
        ),
        (
            vec!["render", "cube.obj", "out.png", "--clip", "walk"],
            "skeleton",
        ),
        (
            vec!["render", "cube.obj", "out.png", "--supersample", "9"],
            "supersampling",
        ),
        (
            vec!["sheet", "cube.obj", "missing.obj", "out.png"],
            "missing.obj",
        ),
        (vec!["sheet", "cube.obj", "sheet.obj"], "png"),
    ] {
        let o = populace(dir.path(), &args);
        let (_, se) = text(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {se}");
        assert!(se.contains(needle), "{args:?}: {se}");
        assert!(!dir.path().join("out.png").exists(), "{args:?}");
        assert!(!dir.path().join("out.jpg").exists(), "{args:?}");
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["cube.obj"], "no partial or temporary files");
}

#[test]
fn render_posed_reference_and_a_sheet_of_examples() {
    let Some(mh) = makehuman() else { return };
    let dir = tempfile::tempdir().unwrap();
    let glb = mh.join("reference-low.glb");
    let o = populace(
        dir.path(),
        &[
            "render",
            glb.to_str().unwrap(),
            "walk.png",
            "--clip",
            "walk",
            "--time",
            "0.25",
            "--view",
            "side",
            "--size",
            "240x320",
            "--landmarks",
            "--contours",
        ],
    );
    assert!(o.status.success(), "{}", text(&o).1);
    assert_eq!(png_size(&dir.path().join("walk.png")), (240, 320));
    assert!(colours(&dir.path().join("walk.png")) > 200);
    let mut args: Vec<String> = vec!["sheet".into()];
    for i in 0..6 {
        args.push(
            mh.join(format!("examples-low/body_{i:03}.obj"))
                .to_string_lossy()
                .into(),
        );
    }
    args.extend(["sheet.png", "--cols", "3", "--size", "600x500"].map(String::from));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = populace(dir.path(), &refs);
    let (so, se) = text(&o);
    assert!(o.status.success(), "{se}");
    assert!(so.contains("6 models"), "{so}");
    assert_eq!(png_size(&dir.path().join("sheet.png")), (600, 500));
}
