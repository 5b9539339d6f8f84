//! Batches: what to make (random draws, ranges and grids over parameters, or a JSON spec),
//! split deterministically into shards for a farm, each member with a stable name.
//!
//! A spec expands to an ordered list of [`Member`]s; member `j`'s name and parameters depend
//! only on the spec and `j`, so shard `i/n` (members with `j % n == i`) on one machine and a
//! re-run after a crash make exactly the same files. Running the members is the binary's job
//! (it writes with `io::write_atomic` and skips members whose files are complete).

use crate::error::{Error, Result};
use crate::geom::Real;
use std::collections::BTreeMap;

/// One axis of a grid: a parameter stepped from `start` to `end` by `step`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Range {
    /// Parameter name: a measurement (`stature`, in cm) or an annotation (`weight`, 0..1).
    pub name: String,
    /// First value.
    pub start: Real,
    /// Last value (included when the steps land on it).
    pub end: Real,
    /// Step (> 0).
    pub step: Real,
}

impl Range {
    /// Parses `name=start..end:step` (or `name=value` for a single value).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the text and the expected form.
    pub fn parse(s: &str) -> Result<Range> {
        let bad = || {
            Error::invalid(
                format!("--param {s}"),
                "not of the form name=start..end:step or name=value",
                "write e.g. stature=150..195:5 or weight=0.5",
            )
        };
        let (name, rest) = s.split_once('=').ok_or_else(bad)?;
        let num = |t: &str| {
            t.trim()
                .parse::<Real>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(bad)
        };
        let r = match rest.split_once("..") {
            Some((a, b)) => {
                let (end, step) = match b.split_once(':') {
                    Some((e, st)) => (num(e)?, num(st)?),
                    None => (num(b)?, 1.0),
                };
                Range {
                    name: name.trim().to_string(),
                    start: num(a)?,
                    end,
                    step,
                }
            }
            None => {
                let v = num(rest)?;
                Range {
                    name: name.trim().to_string(),
                    start: v,
                    end: v,
                    step: 1.0,
                }
            }
        };
        if let Some((_, msg, hint)) = r.problem() {
            return Err(Error::invalid(format!("--param {s}"), msg, hint));
        }
        Ok(r)
    }

    /// What makes the range unusable, if anything: the field (for a JSON pointer), what is
    /// wrong and what to do.
    fn problem(&self) -> Option<(&'static str, String, String)> {
        let example = "e.g. stature=150..195:5, or {\"name\": \"stature\", \"start\": 150, \"end\": 195, \"step\": 5}";
        if self.name.trim().is_empty() {
            return Some((
                "name",
                "the range has no parameter name".into(),
                format!("name a measurement or an annotation, {example}"),
            ));
        }
        for (field, v) in [
            ("start", self.start),
            ("end", self.end),
            ("step", self.step),
        ] {
            if !v.is_finite() {
                return Some((
                    field,
                    format!("{field} {v} is not a finite number"),
                    format!("give numbers, {example}"),
                ));
            }
        }
        if self.step <= 0.0 {
            return Some((
                "step",
                format!(
                    "the step of {:?} is {}; a range needs a step > 0",
                    self.name, self.step
                ),
                format!("give a positive step, {example}"),
            ));
        }
        if self.end < self.start {
            return Some((
                "end",
                format!(
                    "the range of {:?} ends ({}) below its start ({})",
                    self.name, self.end, self.start
                ),
                "write the range from its low value to its high value".into(),
            ));
        }
        None
    }

    /// How many values the range has (as a float, so a tiny step cannot overflow a count).
    fn len(&self) -> Real {
        ((self.end - self.start) / self.step + 1e-9).floor() + 1.0
    }

    /// The values of a range that [`Spec::check`] accepted (its length is within the cap).
    fn values(&self) -> Vec<Real> {
        let n = self.len() as usize;
        (0..n).map(|i| self.start + i as Real * self.step).collect()
    }
}

/// Most members a batch makes unless the caller raises the cap (`populace batch
/// --max-bodies N`): the members are listed before anything runs, so a mistaken step
/// (`stature=150..190:1e-10`) is refused at once instead of filling memory.
pub const MAX_MEMBERS: usize = 100_000;

/// What a batch makes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Spec {
    /// `count` random draws.
    Random {
        /// Members.
        count: usize,
        /// Seed of the draws.
        seed: u64,
        /// Truncation in sigma.
        #[serde(default = "default_truncate")]
        truncate: Real,
        /// Minimum whitened distance between members.
        #[serde(default)]
        min_distance: Real,
    },
    /// Every combination of the ranges (the first range varies slowest).
    Grid {
        /// The axes.
        ranges: Vec<Range>,
        /// Measurements held at the starting body's values while the ranges are reached
        /// (none: the rest follow the data).
        #[serde(default)]
        pins: Vec<String>,
    },
    /// Explicit members, each a map of parameter values.
    List {
        /// The members' parameters.
        members: Vec<BTreeMap<String, Real>>,
        /// Measurements held, as in a grid.
        #[serde(default)]
        pins: Vec<String>,
    },
}

fn default_truncate() -> Real {
    2.5
}

/// One body to make.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Member {
    /// Position in the batch.
    pub index: usize,
    /// File stem, e.g. `body_0042` or `stature_175_weight_0.5`.
    pub name: String,
    /// Parameter values (empty for random draws).
    pub params: BTreeMap<String, Real>,
}

impl Spec {
    /// Parses a JSON spec (`{"kind": "grid", "ranges": [...]}` etc.).
    ///
    /// # Errors
    /// [`Error::Invalid`] with serde's message and the expected form.
    pub fn from_json(text: &str) -> Result<Spec> {
        serde_json::from_str(text).map_err(|e| {
            Error::invalid(
                "batch spec",
                format!("line {}: {e}", e.line()),
                "write {\"kind\": \"random\", \"count\": 100, \"seed\": 7}, {\"kind\": \"grid\", \"ranges\": [{\"name\": \"stature\", \"start\": 150, \"end\": 190, \"step\": 10}]} or {\"kind\": \"list\", \"members\": [{\"weight\": 0.3}]}; grids and lists may add \"pins\": [\"waist\"]",
            )
        })
    }

    /// The measurements the spec pins (none for random draws).
    pub fn pins(&self) -> &[String] {
        match self {
            Spec::Random { .. } => &[],
            Spec::Grid { pins, .. } | Spec::List { pins, .. } => pins,
        }
    }

    /// Checks the spec and counts its members: every range usable (a name, step > 0, end
    /// >= start), no parameter twice in a grid, at least one member and at most `max`.
    ///
    /// # Errors
    /// [`Error::Invalid`] with the JSON pointer of what is wrong as its context (so
    /// [`Error::in_file`] names the spec file and the place); [`Error::Limit`] for more than
    /// `max` members, with the count.
    pub fn check(&self, max: usize) -> Result<usize> {
        let empty = |at: &str, msg: &str| {
            Err(Error::invalid(
                at,
                format!("the batch is empty: {msg}"),
                "give at least one member: a count > 0, a range, or a member in the list",
            ))
        };
        let total: Real = match self {
            Spec::Random { count: 0, .. } => return empty("/count", "count is 0"),
            Spec::Random { count, .. } => *count as Real,
            Spec::Grid { ranges, .. } if ranges.is_empty() => {
                return empty("/ranges", "the grid has no ranges");
            }
            Spec::Grid { ranges, .. } => {
                for (i, r) in ranges.iter().enumerate() {
                    if let Some((field, msg, hint)) = r.problem() {
                        return Err(Error::invalid(format!("/ranges/{i}/{field}"), msg, hint));
                    }
                    if ranges[..i].iter().any(|q| q.name == r.name) {
                        return Err(Error::invalid(
                            format!("/ranges/{i}/name"),
                            format!("{:?} has two ranges", r.name),
                            "give each parameter one range",
                        ));
                    }
                }
                ranges.iter().map(Range::len).product()
            }
            Spec::List { members, .. } if members.is_empty() => {
                return empty("/members", "the list has no members");
            }
            Spec::List { members, .. } => members.len() as Real,
        };
        if total > max as Real {
            return Err(Error::limit(
                "batch",
                format!("the spec makes {total:.0} bodies"),
                max,
                format!(
                    "check the counts and steps (a step of 1e-10 makes billions); to make that many, raise the cap with --max-bodies {total:.0}"
                ),
            ));
        }
        Ok(total as usize)
    }

    /// The members, in order, after [`Spec::check`] with the cap `max`.
    ///
    /// # Errors
    /// As [`Spec::check`].
    pub fn members(&self, max: usize) -> Result<Vec<Member>> {
        self.check(max)?;
        Ok(match self {
            Spec::Random { count, .. } => {
                let w = count.max(&1).to_string().len().max(4);
                (0..*count)
                    .map(|i| Member {
                        index: i,
                        name: format!("body_{i:0w$}"),
                        params: BTreeMap::new(),
                    })
                    .collect()
            }
            Spec::Grid { ranges, .. } => {
                let axes: Vec<Vec<Real>> = ranges.iter().map(Range::values).collect();
                let total: usize = axes.iter().map(Vec::len).product();
                (0..total)
                    .map(|i| {
                        let mut rem = i;
                        let mut params = BTreeMap::new();
                        let mut parts = Vec::new();
                        for (r, vals) in ranges.iter().zip(&axes).rev() {
                            let v = vals[rem % vals.len()];
                            rem /= vals.len();
                            params.insert(r.name.clone(), v);
                            parts.push(format!("{}_{}", r.name, fmt_value(v)));
                        }
                        parts.reverse();
                        Member {
                            index: i,
                            name: parts.join("_"),
                            params,
                        }
                    })
                    .collect()
            }
            Spec::List { members, .. } => {
                let w = members.len().max(1).to_string().len().max(4);
                members
                    .iter()
                    .enumerate()
                    .map(|(i, p)| Member {
                        index: i,
                        name: format!("body_{i:0w$}"),
                        params: p.clone(),
                    })
                    .collect()
            }
        })
    }
}

/// A value as it appears in a file name: up to 3 decimals, trailing zeros trimmed.
fn fmt_value(v: Real) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.replace('-', "m")
}

/// Shard `i` of `n`: which members this machine makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard (0-based).
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// Parses `i/n` (0 <= i < n).
    ///
    /// # Errors
    /// [`Error::Invalid`] for another form or `i >= n`.
    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || {
            Error::invalid(
                format!("--shard {s}"),
                "not of the form i/n with 0 <= i < n",
                "write e.g. --shard 3/16 (SLURM: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT)",
            )
        };
        let (a, b) = s.split_once('/').ok_or_else(bad)?;
        let (index, count) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// True when member `j` belongs to this shard (round robin, so shards are balanced).
    pub fn owns(&self, j: usize) -> bool {
        j % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_grids_and_names() {
        let r = Range::parse("stature=150..195:5").unwrap();
        assert_eq!(r.values().len(), 10);
        assert_eq!(*r.values().last().unwrap(), 195.0);
        let w = Range::parse("weight=0.2..0.8:0.3").unwrap();
        assert_eq!(w.values(), vec![0.2, 0.5, 0.8]);
        assert!(Range::parse("stature=195..150:5").is_err());
        assert!(Range::parse("stature").is_err());
        assert!(Range::parse("x=1..2:0").is_err());
        let g = Spec::Grid {
            ranges: vec![r, w],
            pins: Vec::new(),
        }
        .members(MAX_MEMBERS)
        .unwrap();
        assert_eq!(g.len(), 30);
        assert_eq!(g[0].name, "stature_150_weight_0.2");
        assert_eq!(g[1].name, "stature_150_weight_0.5");
        assert_eq!(g[29].params["stature"], 195.0);
        let names: std::collections::BTreeSet<_> = g.iter().map(|m| m.name.clone()).collect();
        assert_eq!(names.len(), 30, "names are unique");
    }

    #[test]
    fn shards_partition_the_batch() {
        let m = Spec::Random {
            count: 101,
            seed: 1,
            truncate: 2.5,
            min_distance: 0.0,
        }
        .members(MAX_MEMBERS)
        .unwrap();
        let shards: Vec<Shard> = (0..4)
            .map(|i| Shard::parse(&format!("{i}/4")).unwrap())
            .collect();
        for mem in &m {
            assert_eq!(shards.iter().filter(|s| s.owns(mem.index)).count(), 1);
        }
        assert_eq!(m[7].name, "body_0007");
        assert!(Shard::parse("4/4").is_err() && Shard::parse("1-4").is_err());
    }

    #[test]
    fn json_specs() {
        let s = Spec::from_json(r#"{"kind": "random", "count": 3, "seed": 9}"#).unwrap();
        assert_eq!(s.members(MAX_MEMBERS).unwrap().len(), 3);
        let s =
            Spec::from_json(r#"{"kind": "list", "members": [{"weight": 0.3}, {"muscle": 0.9}]}"#)
                .unwrap();
        assert_eq!(s.members(MAX_MEMBERS).unwrap()[1].params["muscle"], 0.9);
        let e = Spec::from_json(r#"{"kind": "spiral"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("kind"), "{e}");
    }

    #[test]
    fn unusable_ranges_empty_and_huge_batches_are_refused() {
        let grid = |step: Real, end: Real| Spec::Grid {
            ranges: vec![Range {
                name: "stature".into(),
                start: 150.0,
                end,
                step,
            }],
            pins: Vec::new(),
        };
        let e = grid(0.0, 190.0)
            .members(MAX_MEMBERS)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "/ranges/0/step: the step of \"stature\" is 0; a range needs a step > 0\n  what to do: give a positive step, e.g. stature=150..195:5, or {\"name\": \"stature\", \"start\": 150, \"end\": 195, \"step\": 5}"
        );
        assert!(grid(-1.0, 190.0).check(MAX_MEMBERS).is_err());
        let e = grid(1.0, 140.0).check(MAX_MEMBERS).unwrap_err().to_string();
        assert!(
            e.starts_with(
                "/ranges/0/end: the range of \"stature\" ends (140) below its start (150)"
            ),
            "{e}"
        );
        // A tiny step is refused before anything is allocated, and the cap can be raised.
        let t = std::time::Instant::now();
        let e = grid(1e-10, 190.0)
            .members(MAX_MEMBERS)
            .unwrap_err()
            .to_string();
        assert!(t.elapsed() < std::time::Duration::from_secs(1));
        assert!(
            e.starts_with("batch: the spec makes 4000000000")
                && e.contains(" bodies (limit 100000)")
                && e.contains("raise the cap with --max-bodies 4000000000"),
            "{e}"
        );
        assert_eq!(grid(1.0, 190.0).check(40).unwrap_err().exit_code(), 2);
        assert_eq!(grid(1.0, 190.0).members(41).unwrap().len(), 41);
        // Empty batches.
        let random = Spec::Random {
            count: 0,
            seed: 1,
            truncate: 2.5,
            min_distance: 0.0,
        };
        let e = random.check(MAX_MEMBERS).unwrap_err().to_string();
        assert!(
            e.starts_with("/count: the batch is empty: count is 0"),
            "{e}"
        );
        let none = Spec::Grid {
            ranges: Vec::new(),
            pins: Vec::new(),
        };
        assert!(
            none.check(MAX_MEMBERS)
                .unwrap_err()
                .to_string()
                .contains("no ranges")
        );
        let list = Spec::List {
            members: Vec::new(),
            pins: Vec::new(),
        };
        assert!(
            list.check(MAX_MEMBERS)
                .unwrap_err()
                .to_string()
                .contains("no members")
        );
        // A parameter twice, and --param's own checks.
        let mut twice = grid(10.0, 190.0);
        if let Spec::Grid { ranges, .. } = &mut twice {
            ranges.push(ranges[0].clone());
        }
        let e = twice.check(MAX_MEMBERS).unwrap_err().to_string();
        assert!(
            e.starts_with("/ranges/1/name: \"stature\" has two ranges"),
            "{e}"
        );
        let e = Range::parse("stature=150..190:0").unwrap_err().to_string();
        assert!(
            e.starts_with("--param stature=150..190:0: the step of \"stature\" is 0"),
            "{e}"
        );
    }
}
