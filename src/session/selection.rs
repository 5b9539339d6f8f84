//! The component selection of the workstation's next analysis: which [`Rule`], and how the
//! `+`/`-` keys and the `t` key move it.
//!
//! The default is the command line's (`populace analyze` without a selection flag): every
//! component that moves the body by at least 1 mm. The thesis's energy threshold is one key
//! (or `rule energy 0.99`) away; on real bodies it keeps one component, overall size.

use crate::error::{Error, Result};
use crate::geom::Real;
use crate::pca::Rule;

/// Per-vertex standard deviations the `+`/`-` keys step through, in mm (a 1-2-3-5 ladder:
/// near 1 mm one step changes the kept count by about one component on body sets).
const MM_LADDER: [Real; 17] = [
    0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0,
];

/// The rule `populace analyze` applies without a selection flag.
pub fn default_rule() -> Rule {
    crate::pca::PcaConfig::default().rule
}

/// `rule` moved by `steps` towards keeping more components (negative: fewer).
///
/// Energy thresholds move by 0.01, ten times finer above 0.99 where the kept count changes
/// fastest, within [0.01, 1]; a minimum standard deviation moves along [`MM_LADDER`] (down
/// keeps more); a count by one, at least 1.
pub fn nudge(rule: Rule, steps: i32) -> Rule {
    let mut r = rule;
    for _ in 0..steps.unsigned_abs() {
        r = step(r, steps > 0);
    }
    r
}

fn step(rule: Rule, more: bool) -> Rule {
    let energy = |t: Real| {
        let d = if more { 0.01 } else { -0.01 };
        let d = if t + d > 0.99 || t > 0.99 {
            d / 10.0
        } else {
            d
        };
        (((t + d) * 1e4).round() / 1e4).clamp(0.01, 1.0)
    };
    match rule {
        Rule::Energy { threshold } => Rule::Energy {
            threshold: energy(threshold),
        },
        Rule::Standardized { threshold } => Rule::Standardized {
            threshold: energy(threshold),
        },
        Rule::MinStd { mm } => {
            let next = if more {
                MM_LADDER.iter().rev().find(|&&v| v < mm - 1e-9)
            } else {
                MM_LADDER.iter().find(|&&v| v > mm + 1e-9)
            };
            Rule::MinStd {
                mm: next.copied().unwrap_or(mm),
            }
        }
        Rule::Count { count } => Rule::Count {
            count: if more {
                count + 1
            } else {
                count.saturating_sub(1).max(1)
            },
        },
    }
}

/// The next kind of rule (the `t` key): per-vertex std 1 mm, the thesis's energy 0.99, the
/// standardized energy 0.95, then a fixed count starting at `kept` (what is kept now).
pub fn next_kind(rule: Rule, kept: usize) -> Rule {
    match rule {
        Rule::MinStd { .. } => Rule::Energy { threshold: 0.99 },
        Rule::Energy { .. } => Rule::Standardized { threshold: 0.95 },
        Rule::Standardized { .. } => Rule::Count { count: kept.max(1) },
        Rule::Count { .. } => default_rule(),
    }
}

/// The console's text of `rule` (what [`parse`] reads back).
pub fn text(rule: &Rule) -> String {
    match *rule {
        Rule::Energy { threshold } => format!("rule energy {threshold}"),
        Rule::Standardized { threshold } => format!("rule standardized {threshold}"),
        Rule::MinStd { mm } => format!("rule min-std {mm}"),
        Rule::Count { count } => format!("rule count {count}"),
    }
}

/// Reads `KIND VALUE` (after the word `rule`): `min-std MM`, `energy T`, `standardized T` or
/// `count K`, checked.
///
/// # Errors
/// [`Error::Invalid`] naming what is wrong and the forms that work.
pub fn parse(kind: Option<&str>, value: Option<&str>) -> Result<Rule> {
    const FORMS: &str = "rule min-std 1 | rule energy 0.99 | rule standardized 0.95 | rule count 8";
    let bad = |msg: String| Error::invalid("rule", msg, FORMS);
    let kind = kind.ok_or_else(|| bad("the kind of rule is missing".into()))?;
    let value = value.ok_or_else(|| bad(format!("the value of rule {kind} is missing")))?;
    let num = || {
        value
            .parse::<Real>()
            .map_err(|_| bad(format!("{value:?} is not a number")))
    };
    let rule = match kind {
        "min-std" | "min-std-mm" | "mm" => Rule::MinStd { mm: num()? },
        "energy" => Rule::Energy { threshold: num()? },
        "standardized" => Rule::Standardized { threshold: num()? },
        "count" => Rule::Count {
            count: value
                .parse()
                .map_err(|_| bad(format!("{value:?} is not a whole number")))?,
        },
        other => return Err(bad(format!("{other:?} is not a kind of rule"))),
    };
    rule.check()?;
    Ok(rule)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nudges_keep_more_or_fewer_and_stop_at_the_ends() {
        let e = |t| Rule::Energy { threshold: t };
        assert_eq!(nudge(e(0.9), 1), e(0.91));
        assert_eq!(nudge(e(0.99), 1), e(0.991), "finer near 1");
        assert_eq!(nudge(e(0.991), -1), e(0.99));
        assert_eq!(nudge(e(1.0), 1), e(1.0), "clamped");
        let m = |mm| Rule::MinStd { mm };
        assert_eq!(nudge(m(1.0), 1), m(0.7), "a lower minimum keeps more");
        assert_eq!(nudge(m(1.0), -2), m(2.0));
        assert_eq!(nudge(m(1.2), 1), m(1.0), "off the ladder: the next rung");
        assert_eq!(nudge(m(0.05), 1), m(0.05));
        let c = |count| Rule::Count { count };
        assert_eq!(nudge(c(1), -1), c(1));
        assert_eq!(nudge(c(3), 2), c(5));
    }

    #[test]
    fn kinds_cycle_back_to_the_default_and_text_reads_back() {
        let mut r = default_rule();
        let mut seen = Vec::new();
        for _ in 0..4 {
            seen.push(r);
            let back = text(&r);
            let mut w = back.split_whitespace().skip(1);
            assert_eq!(parse(w.next(), w.next()).unwrap(), r, "{back}");
            r = next_kind(r, 6);
        }
        assert_eq!(r, default_rule());
        assert!(seen.contains(&Rule::Count { count: 6 }));
        assert!(seen.contains(&Rule::Energy { threshold: 0.99 }));
        let e = parse(Some("energy"), Some("1.5")).unwrap_err().to_string();
        assert!(e.contains("(0, 1]"), "{e}");
        let e = parse(Some("size"), Some("1")).unwrap_err().to_string();
        assert!(e.contains("rule min-std 1"), "{e}");
        assert!(parse(Some("count"), None).is_err());
    }
}
