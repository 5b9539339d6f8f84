//! Sparse skin weights and linear blend skinning.

use crate::geom::{Mat4, Real, Vec3};
use rayon::prelude::*;

/// Influences kept per vertex in memory. Files with more are trimmed to the heaviest eight and
/// renormalized (and [`SkinReport`] says so); exports keep the heaviest four.
pub const MAX_INFLUENCES: usize = 8;

/// What building skin weights changed or found.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct SkinReport {
    /// Vertices whose weights did not sum to 1 (within 1e-3) and were renormalized.
    pub renormalized: usize,
    /// Vertices with more than 4 influences (kept in memory; exports keep the top 4).
    pub over_four: usize,
    /// Vertices with more than [`MAX_INFLUENCES`] influences, trimmed.
    pub trimmed: usize,
    /// Vertices with no positive weight at all.
    pub unweighted: usize,
    /// The first unweighted vertex.
    pub first_unweighted: Option<usize>,
}

/// Per-vertex bone influences in compressed-row form, each row sorted by decreasing weight and
/// summing to 1.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SkinWeights {
    offsets: Vec<u32>,
    joints: Vec<u16>,
    weights: Vec<Real>,
}

impl SkinWeights {
    /// Builds weights from per-vertex `(joint, weight)` lists: repeated joints are merged,
    /// non-positive and non-finite weights dropped, rows trimmed to [`MAX_INFLUENCES`] and
    /// normalized. Unweighted vertices get an empty row and are counted in the report.
    pub fn from_influences<I, R>(rows: I) -> (Self, SkinReport)
    where
        I: IntoIterator<Item = R>,
        R: IntoIterator<Item = (u16, Real)>,
    {
        let mut s = SkinWeights {
            offsets: vec![0],
            ..Default::default()
        };
        let mut report = SkinReport::default();
        let mut row: Vec<(u16, Real)> = Vec::with_capacity(16);
        for (v, r) in rows.into_iter().enumerate() {
            row.clear();
            for (j, w) in r {
                if !(w.is_finite() && w > 0.0) {
                    continue;
                }
                match row.iter_mut().find(|(k, _)| *k == j) {
                    Some(e) => e.1 += w,
                    None => row.push((j, w)),
                }
            }
            row.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            if row.len() > 4 {
                report.over_four += 1;
            }
            if row.len() > MAX_INFLUENCES {
                report.trimmed += 1;
                row.truncate(MAX_INFLUENCES);
            }
            let sum: Real = row.iter().map(|e| e.1).sum();
            if row.is_empty() {
                report.unweighted += 1;
                report.first_unweighted.get_or_insert(v);
            } else {
                if (sum - 1.0).abs() > 1e-3 {
                    report.renormalized += 1;
                }
                for &(j, w) in &row {
                    s.joints.push(j);
                    s.weights.push(w / sum);
                }
            }
            s.offsets.push(s.joints.len() as u32);
        }
        (s, report)
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The joints and weights of vertex `v`, heaviest first.
    pub fn influences(&self, v: usize) -> (&[u16], &[Real]) {
        let (a, b) = (self.offsets[v] as usize, self.offsets[v + 1] as usize);
        (&self.joints[a..b], &self.weights[a..b])
    }

    /// The largest joint index used.
    pub fn max_joint(&self) -> Option<u16> {
        self.joints.iter().copied().max()
    }

    /// The most influential bone of every vertex (`None` if unweighted).
    pub fn dominant(&self) -> Vec<Option<u16>> {
        (0..self.vertex_count())
            .map(|v| self.influences(v).0.first().copied())
            .collect()
    }

    /// Weight of bone `b` at every vertex (dense).
    pub fn bone_weights(&self, b: u16) -> Vec<Real> {
        (0..self.vertex_count())
            .map(|v| {
                let (j, w) = self.influences(v);
                j.iter().position(|&k| k == b).map_or(0.0, |i| w[i])
            })
            .collect()
    }

    /// The heaviest four influences of `v`, renormalized, as glTF `JOINTS_0` / `WEIGHTS_0`
    /// (unused slots are joint 0 with weight 0).
    pub fn top4(&self, v: usize) -> ([u16; 4], [f32; 4]) {
        let (j, w) = self.influences(v);
        let k = j.len().min(4);
        let sum: Real = w[..k].iter().sum();
        let mut jo = [0u16; 4];
        let mut wo = [0f32; 4];
        for i in 0..k {
            jo[i] = j[i];
            wo[i] = (w[i] / sum) as f32;
        }
        // Make the f32 weights sum to 1 as closely as f32 allows (the validator checks it).
        if k > 0 {
            let s: f32 = wo[1..k].iter().sum();
            wo[0] = 1.0 - s;
        }
        (jo, wo)
    }

    /// Linear blend skinning of `rest` by the skinning matrices `skin` (one per joint).
    /// Unweighted vertices stay where they are.
    ///
    /// # Performance
    /// O(V * influences); parallel over vertex chunks above 8k vertices.
    pub fn apply(&self, rest: &[Vec3], skin: &[Mat4]) -> Vec<Vec3> {
        let rows: Vec<[Real; 12]> = skin.iter().map(affine_rows).collect();
        let mut out = vec![Vec3::zeros(); rest.len()];
        let work = |(chunk_i, chunk): (usize, &mut [Vec3])| {
            let base = chunk_i * CHUNK;
            for (k, o) in chunk.iter_mut().enumerate() {
                let v = base + k;
                *o = self.skin_one(v, &rest[v], &rows);
            }
        };
        if rest.len() > 8192 {
            out.par_chunks_mut(CHUNK).enumerate().for_each(work);
        } else {
            out.chunks_mut(CHUNK).enumerate().for_each(work);
        }
        out
    }

    /// Skins only the vertices `which` (e.g. landmark vertices during skeleton fitting).
    pub fn apply_subset(&self, rest: &[Vec3], skin: &[Mat4], which: &[usize]) -> Vec<Vec3> {
        let rows: Vec<[Real; 12]> = skin.iter().map(affine_rows).collect();
        which
            .iter()
            .map(|&v| self.skin_one(v, &rest[v], &rows))
            .collect()
    }

    #[inline]
    fn skin_one(&self, v: usize, p: &Vec3, rows: &[[Real; 12]]) -> Vec3 {
        if v >= self.vertex_count() {
            return *p;
        }
        let (js, ws) = self.influences(v);
        if js.is_empty() {
            return *p;
        }
        let mut m = [0.0; 12];
        for (&j, &w) in js.iter().zip(ws) {
            let r = &rows[j as usize];
            for i in 0..12 {
                m[i] += w * r[i];
            }
        }
        Vec3::new(
            m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3],
            m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
            m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11],
        )
    }
}

const CHUNK: usize = 2048;

fn affine_rows(m: &Mat4) -> [Real; 12] {
    let mut r = [0.0; 12];
    for i in 0..3 {
        for j in 0..4 {
            r[i * 4 + j] = m[(i, j)];
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn rows_are_merged_sorted_trimmed_normalized() {
        let rows = vec![
            vec![(1u16, 0.2), (0, 0.6), (1, 0.2)],
            vec![(0, 0.0)],
            (0..10u16).map(|j| (j, 1.0 + j as f64)).collect::<Vec<_>>(),
        ];
        let (s, rep) = SkinWeights::from_influences(rows);
        assert_eq!(s.influences(0).0, &[0, 1]);
        assert_relative_eq!(s.influences(0).1[0], 0.6, epsilon = 1e-12);
        assert_eq!(rep.unweighted, 1);
        assert_eq!(rep.first_unweighted, Some(1));
        assert_eq!(rep.trimmed, 1);
        assert_eq!(rep.over_four, 1);
        assert_eq!(s.influences(2).0.len(), MAX_INFLUENCES);
        assert_relative_eq!(s.influences(2).1.iter().sum::<f64>(), 1.0, epsilon = 1e-12);
        let (j, w) = s.top4(2);
        assert_eq!(j, [9, 8, 7, 6]);
        assert!((w.iter().sum::<f32>() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn blends_matrices() {
        let (s, _) = SkinWeights::from_influences(vec![vec![(0u16, 0.5), (1, 0.5)]]);
        let mut t = Mat4::identity();
        t[(0, 3)] = 2.0;
        let out = s.apply(&[Vec3::new(1.0, 0.0, 0.0)], &[Mat4::identity(), t]);
        assert_relative_eq!(out[0], Vec3::new(2.0, 0.0, 0.0), epsilon = 1e-12);
    }
}
