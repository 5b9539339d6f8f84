//! Orthographic silhouettes against a projection of the triangles written here, without
//! the library's camera or rasterizer: IoU must be at least 0.99.

use super::unit_cube;
use crate::common::makehuman;
use populace::geom::Vec3;
use populace::io;
use populace::render::{Camera, Floor, Projection, RenderOptions, Rgb, pixel, render_mesh};
use populace::{Mesh, Model};

const KEY: Rgb = Rgb(255, 0, 255);

/// Screen coordinates of a point for an orthographic camera at yaw 0 (front) or 90° (side),
/// pitch 0, `height` metres tall, centred on `c`, in a `w` x `h` image.
fn project(p: &Vec3, c: &Vec3, side: bool, height: f64, w: u32, h: u32) -> (f64, f64) {
    let s = h as f64 / height;
    // Front: image right is +X. Side (camera on +X looking at -X): image right is -Z.
    let right = if side { -(p.z - c.z) } else { p.x - c.x };
    (w as f64 / 2.0 + right * s, h as f64 / 2.0 - (p.y - c.y) * s)
}

/// Pixels whose centre lies in some triangle, by a plain point-in-triangle test.
fn reference_mask(mesh: &Mesh, c: &Vec3, side: bool, height: f64, w: u32, h: u32) -> Vec<bool> {
    let mut m = vec![false; (w * h) as usize];
    let pts: Vec<(f64, f64)> = mesh
        .positions
        .iter()
        .map(|p| project(p, c, side, height, w, h))
        .collect();
    for t in &mesh.triangles {
        let [a, b, d] = t.map(|i| pts[i as usize]);
        let cross = |o: (f64, f64), u: (f64, f64), q: (f64, f64)| {
            (u.0 - o.0) * (q.1 - o.1) - (u.1 - o.1) * (q.0 - o.0)
        };
        let area = cross(a, b, d);
        if area.abs() < 1e-12 {
            continue;
        }
        let xs = [a.0, b.0, d.0];
        let ys = [a.1, b.1, d.1];
        let x0 = xs
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as u32;
        let x1 = (xs.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as u32).min(w - 1);
        let y0 = ys
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            .floor()
            .max(0.0) as u32;
        let y1 = (ys.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil() as u32).min(h - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let q = (x as f64 + 0.5, y as f64 + 0.5);
                let (e0, e1, e2) = (cross(b, d, q), cross(d, a, q), cross(a, b, q));
                let inside = if area > 0.0 {
                    e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0
                } else {
                    e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0
                };
                if inside {
                    m[(y * w + x) as usize] = true;
                }
            }
        }
    }
    m
}

/// IoU of the library's orthographic render with the reference mask.
fn silhouette_iou(mesh: &Mesh, side: bool, w: u32, h: u32) -> f64 {
    let b = mesh.bounds();
    let c = b.center();
    let height = b.extent().y.max(b.extent().x).max(b.extent().z) * 1.1;
    let cam = Camera {
        target: c,
        yaw: if side {
            std::f64::consts::FRAC_PI_2
        } else {
            0.0
        },
        pitch: 0.0,
        distance: b.diagonal() * 2.0,
        projection: Projection::Orthographic { height },
        near: 1e-3,
    };
    let opts = RenderOptions {
        background: (KEY, KEY),
        floor: Floor::None,
        ..RenderOptions::sized(w, h)
    };
    let img = render_mesh(mesh, &cam, &opts).unwrap();
    let want = reference_mask(mesh, &c, side, height, w, h);
    let (mut inter, mut union) = (0usize, 0usize);
    for y in 0..h {
        for x in 0..w {
            let got = pixel(&img, x, y).unwrap() != KEY;
            let exp = want[(y * w + x) as usize];
            inter += (got && exp) as usize;
            union += (got || exp) as usize;
        }
    }
    assert!(union > (w * h / 50) as usize, "the mesh covers a real area");
    inter as f64 / union as f64
}

#[test]
fn cube_silhouette_matches_the_projection() {
    let cube = unit_cube();
    for side in [false, true] {
        let iou = silhouette_iou(&cube, side, 101, 77);
        assert!(iou >= 0.99, "cube side={side}: IoU {iou}");
    }
}

#[test]
fn makehuman_silhouettes_match_the_projection() {
    let Some(mh) = makehuman() else { return };
    for name in [
        "reference-low.glb",
        "reference.glb",
        "examples/body_005.obj",
    ] {
        let m: Model = io::load(mh.join(name)).unwrap();
        for side in [false, true] {
            let iou = silhouette_iou(&m.mesh, side, 300, 400);
            assert!(iou >= 0.99, "{name} side={side}: IoU {iou}");
        }
    }
}
