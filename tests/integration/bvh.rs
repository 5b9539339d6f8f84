//! Closest-point and ray queries on the MakeHuman bodies against brute force, and the
//! `bench closest` command on a small mesh.

use crate::common::{makehuman, populace, text};
use populace::bvh::{Bvh, Facing, triangle::closest_on_triangle, triangle::ray_triangle};
use populace::geom::{Real, Vec3};
use populace::{Mesh, io};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn brute(mesh: &Mesh, p: &Vec3) -> Real {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| &mesh.positions[i as usize]);
            (p - closest_on_triangle(p, a, b, c).0).norm_squared()
        })
        .fold(Real::INFINITY, Real::min)
}

#[test]
fn closest_on_a_body_matches_brute_force() {
    let Some(mh) = makehuman() else { return };
    let body = io::load(mh.join("examples/body_000.obj")).unwrap().mesh;
    let bvh = Bvh::from_mesh(&body).unwrap();
    assert_eq!(bvh.triangle_count(), body.triangles.len());
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    // The queries the mesh fit makes: reference vertices (a different body in another pose),
    // the same body in the low topology (near the surface), random points in and around the
    // box, far points, and the body's own vertices (on the surface).
    let mut pts = io::load(mh.join("reference-low.glb"))
        .unwrap()
        .mesh
        .positions;
    let low = io::load(mh.join("examples-low/body_000.obj")).unwrap().mesh;
    pts.extend(low.positions.iter().step_by(7));
    let b = body.bounds();
    let (lo, hi) = (b.min - b.extent() * 0.2, b.max + b.extent() * 0.2);
    pts.extend((0..300).map(|_| {
        Vec3::new(
            rng.random_range(lo.x..hi.x),
            rng.random_range(lo.y..hi.y),
            rng.random_range(lo.z..hi.z),
        )
    }));
    pts.extend([Vec3::new(50.0, 3.0, -20.0), Vec3::new(0.0, -100.0, 0.0)]);
    let hits = bvh.closest_many(&pts);
    for (p, h) in pts.iter().zip(&hits) {
        let want = brute(&body, p);
        assert!(
            (h.distance_sq - want).abs() <= 1e-12 * (1.0 + want),
            "{p:?}: tree {} brute {want}",
            h.distance_sq
        );
        let t = body.triangles[h.triangle as usize].map(|i| body.positions[i as usize]);
        let q = t[0] * h.bary[0] + t[1] * h.bary[1] + t[2] * h.bary[2];
        assert!((q - h.point).norm() < 1e-9);
    }
    for p in body.positions.iter().step_by(11) {
        assert!(bvh.closest(p).distance() < 1e-12);
    }
    // The low topology of the same posed body lies within millimetres of this one.
    let near: Vec<Vec3> = low.positions.iter().step_by(7).copied().collect();
    let d: Vec<Real> = bvh
        .closest_many(&near)
        .iter()
        .map(|h| h.distance())
        .collect();
    let mean = d.iter().sum::<Real>() / d.len() as Real;
    assert!(
        mean < 0.01,
        "low body is {mean} m from the full one on average"
    );
}

#[test]
fn facing_query_on_a_body_keeps_to_the_accepted_side() {
    let Some(mh) = makehuman() else { return };
    let body = io::load(mh.join("examples/body_003.obj")).unwrap().mesh;
    let bvh = Bvh::from_mesh(&body).unwrap();
    let normals = body.vertex_normals();
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for _ in 0..200 {
        let v = rng.random_range(0..body.positions.len());
        // Just outside the surface along the vertex normal; the facing query with that normal
        // must find a point at most as far as the plain one, on an accepted triangle.
        let p = body.positions[v] + normals[v] * 0.004;
        let facing = Facing::new(&normals[v], 1.2).unwrap();
        let plain = bvh.closest(&p);
        let h = bvh.closest_facing(&p, &facing, 0.05).unwrap();
        assert!(h.distance() <= 0.004 + 1e-9);
        assert!(h.distance_sq >= plain.distance_sq);
        assert!(facing.accepts(&bvh.face_normal(h.triangle).unwrap()));
    }
}

#[test]
fn rays_on_a_body_match_brute_force() {
    let Some(mh) = makehuman() else { return };
    let body = io::load(mh.join("examples/body_000.obj")).unwrap().mesh;
    let bvh = Bvh::from_mesh(&body).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let c = body.bounds().center();
    let mut hits = 0;
    for _ in 0..200 {
        // From a camera 3 m in front, towards a random point of the body's box (picking).
        let o = c + Vec3::new(
            rng.random_range(-0.5..0.5),
            rng.random_range(-0.5..0.5),
            3.0,
        );
        let target = body.positions[rng.random_range(0..body.positions.len())];
        let d = target - o;
        let want = body
            .triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|i| &body.positions[i as usize]);
                ray_triangle(&o, &d, a, b, c)
                    .map(|h| h.0)
                    .filter(|t| *t >= 0.0)
            })
            .reduce(Real::min);
        let got = bvh.ray(&o, &d);
        // Through a vertex, several triangles are hit within rounding of each other.
        match (got, want) {
            (Some(g), Some(w)) => assert!((g.t - w).abs() <= 1e-9 * w, "{} vs {w}", g.t),
            (g, w) => assert_eq!(g.map(|h| h.t), w),
        }
        if got.is_some() {
            hits += 1;
        }
    }
    assert!(hits > 150, "{hits} of 200 rays aimed at vertices hit");
}

#[test]
fn bench_closest_runs_on_a_dumped_mesh_and_rejects_bad_points() {
    let dir = tempfile::tempdir().unwrap();
    let mut obj = String::new();
    for v in [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
    ] {
        obj.push_str(&format!("v {} {} {}\n", v[0], v[1], v[2]));
    }
    obj.push_str("f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    std::fs::write(dir.path().join("tet.obj"), obj).unwrap();
    std::fs::write(
        dir.path().join("tet-3.xyz"),
        "0 0 2\n0.2 0.2 0.2\n-1 -1 -1\n",
    )
    .unwrap();
    let o = populace(
        dir.path(),
        &[
            "bench",
            "closest",
            "--mesh",
            "tet.obj",
            "--data",
            "nowhere",
            "--repeats",
            "2",
            "--json",
        ],
    );
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3, "{out}");
    assert_eq!(lines[1]["extra"]["max_abs_dist_err_vs_brute"], 0.0);
    assert!(lines[1]["extra"]["queries_per_s"].as_f64().unwrap() > 0.0);
    let mean = lines[1]["extra"]["mean_dist"].as_f64().unwrap();
    // Corner (0,0,1); 0.2 to three faces from inside; corner (0,0,0).
    let want = (1.0 + 0.2 + 3f64.sqrt()) / 3.0;
    assert!((mean - want).abs() < 1e-12, "{mean} vs {want}");

    std::fs::write(dir.path().join("bad.xyz"), "0 0 0\n1 two 3\n").unwrap();
    let o = populace(
        dir.path(),
        &[
            "bench",
            "closest",
            "--mesh",
            "tet.obj",
            "--queries",
            "bad.xyz",
            "--data",
            "nowhere",
        ],
    );
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("bad.xyz:2"), "{err}");
}
