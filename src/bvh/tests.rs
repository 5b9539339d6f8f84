//! The tree against brute force on synthetic meshes: spheres, soups, degenerate and flat ones.

use super::triangle::{closest_on_triangle, ray_triangle};
use super::*;
use crate::mesh::fixtures;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The oracle: every triangle, no tree.
fn brute_closest(pos: &[Vec3], tris: &[[u32; 3]], p: &Vec3) -> Real {
    tris.iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| &pos[i as usize]);
            (p - closest_on_triangle(p, a, b, c).0).norm_squared()
        })
        .fold(Real::INFINITY, Real::min)
}

fn brute_ray(pos: &[Vec3], tris: &[[u32; 3]], o: &Vec3, d: &Vec3) -> Option<Real> {
    tris.iter()
        .filter_map(|t| {
            let [a, b, c] = t.map(|i| &pos[i as usize]);
            ray_triangle(o, d, a, b, c)
                .map(|h| h.0)
                .filter(|t| *t >= 0.0)
        })
        .reduce(Real::min)
}

/// A UV sphere of radius 1 (poles are fans, so it has many thin triangles near them).
fn uv_sphere(rings: usize, segments: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut pos = vec![Vec3::new(0.0, 1.0, 0.0)];
    for r in 1..rings {
        let th = std::f64::consts::PI * r as Real / rings as Real;
        for s in 0..segments {
            let ph = std::f64::consts::TAU * s as Real / segments as Real;
            pos.push(Vec3::new(
                th.sin() * ph.cos(),
                th.cos(),
                th.sin() * ph.sin(),
            ));
        }
    }
    pos.push(Vec3::new(0.0, -1.0, 0.0));
    let ring = |r: usize, s: usize| (1 + (r - 1) * segments + s % segments) as u32;
    let last = (pos.len() - 1) as u32;
    let mut tris = Vec::new();
    for s in 0..segments {
        tris.push([0, ring(1, s + 1), ring(1, s)]);
        tris.push([last, ring(rings - 1, s), ring(rings - 1, s + 1)]);
        for r in 1..rings - 1 {
            tris.push([ring(r, s), ring(r, s + 1), ring(r + 1, s)]);
            tris.push([ring(r, s + 1), ring(r + 1, s + 1), ring(r + 1, s)]);
        }
    }
    (pos, tris)
}

fn rand_vec(rng: &mut ChaCha8Rng, s: Real) -> Vec3 {
    Vec3::new(
        rng.random_range(-s..s),
        rng.random_range(-s..s),
        rng.random_range(-s..s),
    )
}

/// Checks `bvh.closest` against brute force at `points`, and the hit's own consistency.
fn assert_matches_brute(pos: &[Vec3], tris: &[[u32; 3]], points: &[Vec3]) {
    let bvh = Bvh::new(pos, tris).unwrap();
    let many = bvh.closest_many(points);
    for (p, m) in points.iter().zip(&many) {
        let h = bvh.closest(p);
        assert_eq!(&h, m, "closest_many differs from closest at {p:?}");
        let want = brute_closest(pos, tris, p);
        assert!(
            (h.distance_sq - want).abs() <= 1e-12 * (1.0 + want),
            "at {p:?}: tree {} brute {want}",
            h.distance_sq
        );
        let [a, b, c] = tris[h.triangle as usize].map(|i| pos[i as usize]);
        let w = h.bary;
        assert!((a * w[0] + b * w[1] + c * w[2] - h.point).norm() < 1e-9);
        assert!(((p - h.point).norm_squared() - h.distance_sq).abs() < 1e-12);
    }
}

#[test]
fn sphere_matches_brute_force_near_and_far() {
    let (pos, tris) = uv_sphere(24, 32);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut pts: Vec<Vec3> = (0..600)
        .map(|_| {
            let d = rand_vec(&mut rng, 1.0).normalize();
            d * rng.random_range(0.9..1.1)
        })
        .collect();
    pts.extend((0..100).map(|_| rand_vec(&mut rng, 50.0)));
    pts.push(Vec3::zeros());
    pts.push(Vec3::new(1e6, -3e5, 2e5));
    assert_matches_brute(&pos, &tris, &pts);
}

#[test]
fn points_on_the_surface_have_zero_distance() {
    let (pos, tris) = uv_sphere(16, 20);
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..500 {
        let t = tris[rng.random_range(0..tris.len())];
        let (u, v): (Real, Real) = (rng.random(), rng.random());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        let [a, b, c] = t.map(|i| pos[i as usize]);
        let p = a + (b - a) * u + (c - a) * v;
        assert!(bvh.closest(&p).distance() < 1e-12);
    }
    // Every vertex is on the surface too.
    for p in &pos {
        assert!(bvh.closest(p).distance() < 1e-12);
    }
}

#[test]
fn degenerate_triangles_are_queried_as_their_edges() {
    // A flat 3x3 grid, plus slivers: a collinear triangle, a repeated corner, a point triangle,
    // and the same triangle twice.
    let mut pos: Vec<Vec3> = (0..16)
        .map(|i| Vec3::new((i % 4) as Real, (i / 4) as Real, 0.0))
        .collect();
    pos.extend([
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::new(1.0, 1.0, 2.0),
        Vec3::new(3.0, 3.0, 2.0),
        Vec3::new(5.0, 5.0, 5.0),
    ]);
    let mut tris = Vec::new();
    for y in 0..3u32 {
        for x in 0..3u32 {
            let i = y * 4 + x;
            tris.push([i, i + 1, i + 5]);
            tris.push([i, i + 5, i + 4]);
        }
    }
    tris.extend([
        [16, 17, 18],
        [16, 16, 18],
        [19, 19, 19],
        [0, 1, 5],
        [0, 1, 5],
    ]);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let pts: Vec<Vec3> = (0..2_000)
        .map(|_| rand_vec(&mut rng, 6.0) + Vec3::repeat(1.5))
        .collect();
    assert_matches_brute(&pos, &tris, &pts);
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let h = bvh.closest(&Vec3::new(5.0, 5.0, 5.5));
    assert_eq!(h.triangle, 20);
    assert!((h.distance() - 0.5).abs() < 1e-12);
    assert_eq!(bvh.face_normal(19), Some(Vec3::zeros()));
    assert_eq!(bvh.face_normal(0), Some(Vec3::z()));
}

#[test]
fn all_triangles_at_one_point_still_build_a_shallow_tree() {
    let pos = vec![Vec3::new(1.0, 2.0, 3.0)];
    let tris = vec![[0, 0, 0]; 1000];
    let bvh = Bvh::new(&pos, &tris).unwrap();
    assert!(bvh.depth() <= 12, "depth {}", bvh.depth());
    let h = bvh.closest(&Vec3::zeros());
    assert!((h.distance_sq - 14.0).abs() < 1e-12);
}

#[test]
fn fixtures_match_brute_force() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for m in [fixtures::cube(), fixtures::tetra()] {
        let pts: Vec<Vec3> = (0..500).map(|_| rand_vec(&mut rng, 2.0)).collect();
        assert_matches_brute(&m.positions, &m.triangles, &pts);
        assert_eq!(
            Bvh::from_mesh(&m).unwrap().triangle_count(),
            m.triangles.len()
        );
    }
}

#[test]
fn within_respects_the_bound() {
    let (pos, tris) = uv_sphere(12, 16);
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let p = Vec3::new(0.0, 0.0, 3.0);
    let d = bvh.closest(&p).distance();
    assert!(bvh.closest_within(&p, d * 0.99).is_none());
    assert_eq!(bvh.closest_within(&p, d), Some(bvh.closest(&p)));
    assert!(bvh.closest_within(&p, -1.0).is_none());
    assert!(bvh.closest_within(&p, Real::NAN).is_none());
}

#[test]
fn facing_filter_skips_the_wrong_side() {
    // Two parallel plates facing each other: z = 0 facing +z, z = 0.1 facing -z.
    let pos = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(-1.0, -1.0, 0.1),
        Vec3::new(0.0, 1.0, 0.1),
        Vec3::new(1.0, -1.0, 0.1),
    ];
    let tris = vec![[0, 1, 2], [3, 4, 5]];
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let p = Vec3::new(0.0, 0.0, 0.08);
    assert_eq!(bvh.closest(&p).triangle, 1);
    let up = Facing::new(&Vec3::new(0.0, 0.0, 2.0), 0.5).unwrap();
    let h = bvh.closest_facing(&p, &up, 1.0).unwrap();
    assert_eq!(h.triangle, 0);
    assert!((h.distance() - 0.08).abs() < 1e-12);
    assert!(bvh.closest_facing(&p, &up, 0.05).is_none());
    let sideways = Facing::new(&Vec3::x(), 0.5).unwrap();
    assert!(bvh.closest_facing(&p, &sideways, 10.0).is_none());
    assert!(Facing::new(&Vec3::zeros(), 0.5).is_none());
    let h = bvh.closest_where(&p, 10.0, |t| t != 1).unwrap();
    assert_eq!(h.triangle, 0);
}

#[test]
fn batch_facing_equals_single_queries() {
    let (pos, tris) = uv_sphere(10, 12);
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let pts: Vec<Vec3> = (0..200).map(|_| rand_vec(&mut rng, 1.5)).collect();
    let mut normals: Vec<Vec3> = (0..200).map(|_| rand_vec(&mut rng, 1.0)).collect();
    normals[3] = Vec3::zeros();
    let many = bvh.closest_many_facing(&pts, &normals, 0.7, 0.5).unwrap();
    for ((p, n), m) in pts.iter().zip(&normals).zip(&many) {
        let one = Facing::new(n, 0.7).and_then(|f| bvh.closest_facing(p, &f, 0.5));
        assert_eq!(&one, m);
    }
    assert!(many[3].is_none());
    assert!(many.iter().filter(|h| h.is_some()).count() > 20);
    let e = bvh.closest_many_facing(&pts, &normals[1..], 0.7, 0.5);
    assert!(
        e.unwrap_err()
            .to_string()
            .contains("200 points but 199 normals")
    );
}

#[test]
fn filtered_matches_brute_force_over_accepted_triangles() {
    let (pos, tris) = uv_sphere(20, 24);
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..300 {
        let p = rand_vec(&mut rng, 1.5);
        let facing = Facing::new(&rand_vec(&mut rng, 1.0), 1.0).unwrap();
        let keep: Vec<[u32; 3]> = (0..tris.len())
            .filter(|&t| facing.accepts(&bvh.face_normal(t as u32).unwrap()))
            .map(|t| tris[t])
            .collect();
        let got = bvh.closest_facing(&p, &facing, 100.0);
        match got {
            None => assert!(keep.is_empty()),
            Some(h) => {
                let want = brute_closest(&pos, &keep, &p);
                assert!((h.distance_sq - want).abs() <= 1e-12 * (1.0 + want));
                assert!(facing.accepts(&bvh.face_normal(h.triangle).unwrap()));
            }
        }
    }
}

#[test]
fn rays_match_brute_force() {
    let (pos, tris) = uv_sphere(16, 24);
    let bvh = Bvh::new(&pos, &tris).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let mut hits = 0;
    for _ in 0..2_000 {
        let o = rand_vec(&mut rng, 3.0);
        // Aimed at a point near the sphere, so most rays hit and some graze.
        let d = (rand_vec(&mut rng, 1.2) - o) * rng.random_range(0.1..10.0);
        let got = bvh.ray(&o, &d);
        let want = brute_ray(&pos, &tris, &o, &d);
        // Through a vertex or an edge, several triangles are hit within rounding of each other.
        match (got, want) {
            (Some(g), Some(w)) => assert!((g.t - w).abs() <= 1e-9 * w, "{} vs {w}", g.t),
            (g, w) => assert_eq!(g.map(|h| h.t), w, "ray {o:?} + t {d:?}"),
        }
        if let Some(h) = got {
            hits += 1;
            let [a, b, c] = tris[h.triangle as usize].map(|i| pos[i as usize]);
            let w = h.bary;
            assert!((a * w[0] + b * w[1] + c * w[2] - (o + d * h.t)).norm() < 1e-9);
        }
    }
    assert!(hits > 500, "only {hits} hits: the test would not test much");
    // Axis-aligned rays (zero direction components) from the centre hit the unit sphere at 1.
    for d in [Vec3::x(), -Vec3::y(), Vec3::z() * 3.0] {
        let h = bvh.ray(&Vec3::zeros(), &d).unwrap();
        assert!((h.t * d.norm() - 1.0).abs() < 0.05, "{}", h.t);
    }
    assert!(bvh.ray(&Vec3::new(0.0, 0.0, 5.0), &Vec3::z()).is_none());
    assert!(bvh.ray(&Vec3::zeros(), &Vec3::zeros()).is_none());
    assert!(bvh.ray_within(&Vec3::zeros(), &Vec3::x(), 0.5).is_none());
}

#[test]
fn the_tree_is_shared_across_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<Bvh>();
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let pos = vec![Vec3::zeros(), Vec3::x(), Vec3::y()];
    let e = Bvh::new(&pos, &[]).unwrap_err().to_string();
    assert!(e.contains("no triangles"), "{e}");
    let e = Bvh::new(&pos, &[[0, 1, 3]]).unwrap_err().to_string();
    assert!(e.contains("triangle 0") && e.contains("index 3"), "{e}");
    let bad = vec![Vec3::zeros(), Vec3::new(Real::NAN, 0.0, 0.0), Vec3::y()];
    let e = Bvh::new(&bad, &[[0, 1, 2]]).unwrap_err().to_string();
    assert!(e.contains("non-finite"), "{e}");
    let bvh = Bvh::new(&pos, &[[0, 1, 2]]).unwrap();
    assert!(
        !bvh.closest(&Vec3::new(Real::NAN, 0.0, 0.0))
            .distance_sq
            .is_finite()
    );
    assert!(
        !bvh.closest(&Vec3::new(Real::INFINITY, 0.0, 0.0))
            .distance_sq
            .is_finite()
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Random triangle soups (any sizes, overlaps, slivers) against brute force.
    #[test]
    fn soups_match_brute_force(seed in any::<u64>(), n in 1usize..300, spread in 0.01f64..10.0) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pos: Vec<Vec3> = (0..n * 3).map(|_| rand_vec(&mut rng, spread)).collect();
        let tris: Vec<[u32; 3]> = (0..n)
            .map(|_| [0; 3].map(|_| rng.random_range(0..pos.len() as u32)))
            .collect();
        let pts: Vec<Vec3> = (0..40).map(|_| rand_vec(&mut rng, spread * 1.5)).collect();
        assert_matches_brute(&pos, &tris, &pts);
    }
}
