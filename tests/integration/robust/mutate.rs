//! The fuzz targets' bodies on deterministic mutations of their seeds, in the ordinary test
//! run: CI gets a panic check of every reader without the instrumented cargo-fuzz build (a
//! cold one takes longer than the whole CI budget). Long fuzzing stays in `fuzz/` and
//! `.ci/fuzz-smoke` (BENCHMARKS.md, `## Robustness`).

use populace::io;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

/// Mutations per seed file.
const MUTATIONS: usize = 5000;

fn seeds(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/seeds")
        .join(target);
    let mut v: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no seeds in {}", dir.display());
    v
}

/// One mutation: byte flips, an interesting value written, a cut, a duplicated or deleted run.
fn mutate(rng: &mut ChaCha8Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..=4) {
        if b.is_empty() {
            b.push(rng.random());
            continue;
        }
        let at = rng.random_range(0..b.len());
        match rng.random_range(0..6) {
            0 => b[at] ^= 1 << rng.random_range(0..8),
            1 => b[at] = [0, 0xff, 0x7f, 0x80, b'-', b'9', b'"', b'{'][rng.random_range(0..8)],
            2 => b.truncate(at),
            3 => {
                let end = (at + rng.random_range(1..64)).min(b.len());
                let run = b[at..end].to_vec();
                b.splice(at..at, run);
            }
            4 => {
                let end = (at + rng.random_range(1..64)).min(b.len());
                b.drain(at..end);
            }
            _ => {
                // A little-endian u32 with a large value: lengths, counts, offsets.
                let v: u32 = [u32::MAX, 1 << 31, 1 << 24, 0][rng.random_range(0..4)];
                for (i, x) in v.to_le_bytes().iter().enumerate() {
                    if let Some(slot) = b.get_mut(at + i) {
                        *slot = *x;
                    }
                }
            }
        }
    }
    b
}

fn no_panic(target: &str, read: impl Fn(&[u8])) {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for (path, seed) in seeds(target) {
        for i in 0..MUTATIONS {
            let input = mutate(&mut rng, &seed);
            if catch_unwind(AssertUnwindSafe(|| read(&input))).is_err() {
                let out = std::env::temp_dir().join(format!("populace-{target}-crash-{i}"));
                std::fs::write(&out, &input).unwrap();
                panic!(
                    "{target}: mutation {i} of {} panics; input saved to {}",
                    path.display(),
                    out.display()
                );
            }
        }
    }
}

#[test]
fn readers_do_not_panic_on_mutated_seeds() {
    no_panic("obj", |d| {
        if let Ok(mesh) = io::obj::parse(d, Path::new("m.obj")) {
            let _ = mesh.ensure_usable("m.obj");
            let _ = mesh.validate();
        }
    });
    no_panic("glb", |d| {
        if let Ok(model) = io::glb::parse(d, Path::new("/nonexistent-populace/m.glb")) {
            let _ = model.mesh.ensure_usable("m.glb");
        }
    });
    no_panic("sidecar", |d| {
        let path = Path::new("m.landmarks.json");
        if let Ok(lm) = io::sidecar::parse(d, path) {
            let _ = lm.check(1000);
            let back = io::sidecar::parse(io::sidecar::to_string(&lm).as_bytes(), path)
                .expect("a written sidecar reads back");
            assert_eq!(back.landmarks.len(), lm.landmarks.len());
        }
    });
    no_panic("db", |d| {
        let _ = io::db::Database::from_bytes(d, Path::new("m.db"));
    });
}
