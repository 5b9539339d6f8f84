//! Component selection: the thesis's m-method (eqs. 3.5-3.6), the same on standardized data,
//! a per-component minimum, a fixed count; each with an optional cap.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Millimetres per model unit: populace models are in metres.
pub const MM_PER_UNIT: f64 = 1000.0;

/// How many components to keep.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "rule", rename_all = "snake_case")]
pub enum Rule {
    /// The thesis's m-method: the smallest count whose cumulative energy g_k / g_total
    /// (eqs. 3.5-3.6) reaches `threshold` (a fraction in (0, 1]; 1 keeps every non-zero one).
    Energy {
        /// Fraction of the total variance to keep.
        threshold: f64,
    },
    /// The m-method on the eigenvalues of the standardized data (every coordinate scaled to
    /// unit variance, i.e. the correlation matrix), so that overall size, which holds about
    /// 99% of the raw variance of a body set, does not decide alone.
    Standardized {
        /// Fraction of the standardized variance to keep.
        threshold: f64,
    },
    /// Every component whose standard deviation, as RMS displacement per vertex, is at least
    /// `mm` millimetres (sqrt(lambda / V)).
    MinStd {
        /// Smallest per-vertex RMS standard deviation kept, in mm.
        mm: f64,
    },
    /// Exactly `count` components (fewer if the data has fewer non-zero ones).
    Count {
        /// Components to keep.
        count: usize,
    },
}

impl Rule {
    /// Checks the rule's parameter.
    ///
    /// # Errors
    /// [`Error::Invalid`] for a threshold outside (0, 1], a negative or non-finite minimum,
    /// or a count of 0.
    pub fn check(&self) -> Result<()> {
        let bad = |msg: String, hint: &str| Err(Error::invalid("component selection", msg, hint));
        match *self {
            Rule::Energy { threshold } | Rule::Standardized { threshold } => {
                if !(threshold > 0.0 && threshold <= 1.0) {
                    return bad(
                        format!("energy threshold {threshold} is not in (0, 1]"),
                        "give a fraction, e.g. 0.99 for 99% of the variance",
                    );
                }
            }
            Rule::MinStd { mm } => {
                if !(mm.is_finite() && mm >= 0.0) {
                    return bad(
                        format!("minimum standard deviation {mm} mm"),
                        "give a non-negative number of millimetres, e.g. 1",
                    );
                }
            }
            Rule::Count { count } => {
                if count == 0 {
                    return bad("a count of 0 components".into(), "keep at least 1");
                }
            }
        }
        Ok(())
    }

    /// True when the rule needs the standardized eigenvalues.
    pub fn needs_standardized(&self) -> bool {
        matches!(self, Rule::Standardized { .. })
    }
}

impl std::fmt::Display for Rule {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rule::Energy { threshold } => write!(f, "energy >= {threshold}"),
            Rule::Standardized { threshold } => write!(f, "standardized energy >= {threshold}"),
            Rule::MinStd { mm } => write!(f, "per-vertex std >= {mm} mm"),
            Rule::Count { count } => write!(f, "{count} components"),
        }
    }
}

/// What one rule keeps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Choice {
    /// The rule.
    pub rule: Rule,
    /// Components it keeps (before any cap).
    pub kept: usize,
    /// Fraction of the raw variance those components hold.
    pub energy: f64,
}

/// The selection made, and what the other rules would have kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Selection {
    /// The rule applied.
    pub rule: Rule,
    /// The cap applied after the rule, if any.
    pub cap: Option<usize>,
    /// Components the rule asked for (before the cap).
    pub by_rule: usize,
    /// Components kept.
    pub kept: usize,
    /// Fraction of the raw variance kept.
    pub energy: f64,
    /// Other rules on the same data (empty unless asked for).
    pub alternatives: Vec<Choice>,
}

/// Cumulative energy g_k / g_total of descending eigenvalues (eqs. 3.5-3.6, as a fraction).
pub fn cumulative_energy(eigenvalues: &[f64]) -> Vec<f64> {
    let total: f64 = eigenvalues.iter().sum();
    let mut acc = 0.0;
    eigenvalues
        .iter()
        .map(|l| {
            acc += l;
            if total > 0.0 { acc / total } else { 0.0 }
        })
        .collect()
}

/// The m-method: the smallest k with `energy[k-1] >= threshold` (all of them at 1.0, within
/// rounding).
pub fn m_method(energy: &[f64], threshold: f64) -> usize {
    // 1e-12 absorbs the rounding of the cumulative sum, so that 1.0 means "all".
    energy
        .iter()
        .position(|&e| e >= threshold - 1e-12)
        .map_or(energy.len(), |i| i + 1)
}

/// Components whose per-vertex RMS standard deviation sqrt(lambda / V) is at least `mm`.
pub fn min_std(eigenvalues: &[f64], vertices: usize, mm: f64) -> usize {
    let v = vertices.max(1) as f64;
    eigenvalues
        .iter()
        .take_while(|&&l| (l / v).sqrt() * MM_PER_UNIT >= mm)
        .count()
}

/// The count `rule` keeps, given the raw eigenvalues and, for [`Rule::Standardized`], the
/// standardized ones.
///
/// # Errors
/// [`Error::Invalid`] when the rule is standardized and no standardized eigenvalues exist.
pub fn count_for(
    rule: &Rule,
    eigenvalues: &[f64],
    standardized: Option<&[f64]>,
    vertices: usize,
) -> Result<usize> {
    let k = match *rule {
        Rule::Energy { threshold } => m_method(&cumulative_energy(eigenvalues), threshold),
        Rule::Standardized { threshold } => {
            let s = standardized.ok_or_else(|| {
                Error::invalid(
                    "component selection",
                    "standardized eigenvalues were not computed",
                    "fit with the standardized rule (PcaConfig::rule) or with alternatives on",
                )
            })?;
            m_method(&cumulative_energy(s), threshold)
        }
        Rule::MinStd { mm } => min_std(eigenvalues, vertices, mm),
        Rule::Count { count } => count,
    };
    Ok(k.min(eigenvalues.len()))
}

/// Applies `rule` and `cap`, and when `alternatives` is set, reports the standard
/// alternatives (energy 0.9 / 0.95 / 0.99 / 0.999 raw and standardized, per-vertex std
/// 0.1 / 1 / 5 mm).
///
/// # Errors
/// As [`count_for`], and [`Rule::check`].
pub fn select(
    rule: &Rule,
    cap: Option<usize>,
    eigenvalues: &[f64],
    standardized: Option<&[f64]>,
    vertices: usize,
    alternatives: bool,
) -> Result<Selection> {
    rule.check()?;
    let energy = cumulative_energy(eigenvalues);
    let energy_at = |k: usize| if k == 0 { 0.0 } else { energy[k - 1] };
    let by_rule = count_for(rule, eigenvalues, standardized, vertices)?;
    // At least one component: a PCA model with none cannot synthesize anything but the mean.
    let kept = cap.map_or(by_rule, |c| by_rule.min(c)).max(1);
    let mut alt = Vec::new();
    if alternatives {
        let mut rules: Vec<Rule> = [0.9, 0.95, 0.99, 0.999]
            .iter()
            .map(|&t| Rule::Energy { threshold: t })
            .collect();
        if standardized.is_some() {
            rules.extend(
                [0.9, 0.95, 0.99, 0.999]
                    .iter()
                    .map(|&t| Rule::Standardized { threshold: t }),
            );
        }
        rules.extend([0.1, 1.0, 5.0].iter().map(|&mm| Rule::MinStd { mm }));
        for r in rules {
            let k = count_for(&r, eigenvalues, standardized, vertices)?;
            alt.push(Choice {
                rule: r,
                kept: k,
                energy: energy_at(k),
            });
        }
    }
    Ok(Selection {
        rule: *rule,
        cap,
        by_rule,
        kept,
        energy: energy_at(kept),
        alternatives: alt,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn m_method_matches_the_thesis_definition() {
        let ev = [6.0, 3.0, 1.0];
        let g = cumulative_energy(&ev);
        assert_eq!(g, vec![0.6, 0.9, 1.0]);
        assert_eq!(m_method(&g, 0.5), 1);
        assert_eq!(m_method(&g, 0.6), 1);
        assert_eq!(m_method(&g, 0.61), 2);
        assert_eq!(m_method(&g, 1.0), 3);
    }

    #[test]
    fn rules_caps_and_alternatives() {
        let ev = [4.0, 1.0, 0.01, 0.0001];
        // sqrt(l / V) * 1000 with V = 1: 2000, 1000, 100, 10 mm.
        assert_eq!(min_std(&ev, 1, 100.0), 3);
        assert_eq!(min_std(&ev, 100, 100.0), 2);
        let s = select(&Rule::Energy { threshold: 0.99 }, None, &ev, None, 1, true).unwrap();
        assert_eq!((s.by_rule, s.kept), (2, 2));
        assert!(s.alternatives.iter().all(|c| !c.rule.needs_standardized()));
        let s = select(
            &Rule::Energy { threshold: 1.0 },
            Some(1),
            &ev,
            None,
            1,
            false,
        )
        .unwrap();
        assert_eq!((s.by_rule, s.kept), (4, 1));
        assert!((s.energy - 4.0 / 5.0101).abs() < 1e-15);
        let std = [1.0, 1.0, 1.0, 1.0];
        let r = Rule::Standardized { threshold: 0.7 };
        let s = select(&r, None, &ev, Some(&std), 1, true).unwrap();
        assert_eq!(s.kept, 3);
        assert!(s.alternatives.iter().any(|c| c.rule.needs_standardized()));
        assert!(select(&r, None, &ev, None, 1, false).is_err());
        assert!(Rule::Energy { threshold: 99.0 }.check().is_err());
        assert!(Rule::Count { count: 0 }.check().is_err());
        let s = select(&Rule::Count { count: 9 }, None, &ev, None, 1, false).unwrap();
        assert_eq!(s.kept, 4);
    }
}
