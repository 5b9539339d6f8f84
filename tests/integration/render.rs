//! The renderer: goldens, silhouettes against an independent projection, plots, terminal
//! cells, and the `render` / `sheet` commands.
//!
//! Goldens live in `tests/fixtures/golden/`. After an intended change of the look, regenerate
//! them with `POPULACE_BLESS=1 cargo test --test integration render`, LOOK at every PNG that
//! changed, and commit them. On a mismatch the test writes `NAME.actual.png` and
//! `NAME.diff.png` to `target/golden-diff/`.

mod cli;
mod golden;
mod silhouette;

use populace::Mesh;
use populace::mesh::Polygons;

/// The unit cube [0,1]^3 as six outward quads (8 vertices).
pub fn unit_cube() -> Mesh {
    let p = |x: f64, y: f64, z: f64| populace::geom::Vec3::new(x, y, z);
    let positions = vec![
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(1., 1., 0.),
        p(0., 1., 0.),
        p(0., 0., 1.),
        p(1., 0., 1.),
        p(1., 1., 1.),
        p(0., 1., 1.),
    ];
    let mut polys = Polygons::new();
    for f in [
        [0, 3, 2, 1],
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [2, 3, 7, 6],
        [1, 2, 6, 5],
        [0, 4, 7, 3],
    ] {
        polys.push(&f);
    }
    Mesh::from_polygons(positions, polys)
}
