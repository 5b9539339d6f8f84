//! The text form of commands.

use super::{Command, LandmarkEdit, Spot};
use crate::error::{Error, Result};
use crate::geom::Real;
use crate::session::Session;
use crate::session::task::Task;
use std::path::PathBuf;

/// The command list the console's `help` prints.
pub const HELP: &str = "\
commands (the keys build the same ones):
  set pcN S          component N to S standard deviations (e.g. set pc1 1.5)
  set NAME V         parameter NAME to V: cm, kg, or an annotation's 0..1 (set stature 182)
  nudge pcN|NAME D   move a component or parameter by D
  pin NAME / unpin NAME   hold a measurement while others move
  reset              the mean body        random [SEED]   a random body
  undo               undo the last body change
  send               queue the body for the batch   clear-batch   empty it
  rule KIND V        how the next analysis selects components: min-std MM (the default,
                     1 mm), energy T (the thesis's, 0 < T <= 1), standardized T, count K
  threshold T        the same as rule energy T
  nudge selection N  N steps towards more components (negative: fewer)
  normalize [all|NAME ...]   fit the reference to examples (background)
  analyze            PCA over the normalized examples (background)
  map                relearn the constrained mapping (background)
  ga PARAM [EXAMPLE] [full]  the thesis's GA for a measurement (background)
  save               write the database and the normalized models
  export [PATH]      write the body as a rigged GLB (default export/body_NNN.glb)
  batch              write the queued bodies to batch/
  images copy|embed|reference   how export, save and batch store the external
                     images of a textured body (default copy; as --images)
  lm EX set NAME V   landmark NAME of example EX to vertex V (or X Y Z: nearest)
  lm EX rename A B / lm EX delete NAME   a landmark or contour of EX
  lm EX detect       place EX's landmarks and contours automatically
  lm EX save         write EX's sidecar; then `normalize EX` fits with it
  help               this list";

fn bad(line: &str, msg: impl Into<String>, hint: &str) -> Error {
    Error::invalid(format!("command {line:?}"), msg, hint)
}

fn number(line: &str, w: Option<&str>, what: &str) -> Result<Real> {
    let w = w.ok_or_else(|| bad(line, format!("{what} is missing"), "see `help`"))?;
    w.parse::<Real>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            bad(
                line,
                format!("{w:?} is not a number"),
                "give a number such as 1.5",
            )
        })
}

/// `pcN` as a 0-based index.
fn component(w: &str) -> Option<usize> {
    w.strip_prefix("pc")
        .and_then(|n| n.parse::<usize>().ok())
        .filter(|&n| n >= 1)
        .map(|n| n - 1)
}

pub(super) fn parse(line: &str, s: &Session) -> Result<Command> {
    let text = line.trim();
    let mut w = text.split_whitespace();
    let Some(head) = w.next() else {
        return Err(bad(line, "empty command", "type `help` for the list"));
    };
    let cmd = match head {
        "set" | "nudge" => {
            let what = w
                .next()
                .ok_or_else(|| bad(line, "what to change is missing", "e.g. `set pc1 1.5`"))?;
            let v = number(line, w.next(), "the value")?;
            match (head, component(what), what) {
                (_, _, "threshold") if head == "set" => Command::SetThreshold(v),
                (_, _, "selection") if head == "nudge" => Command::NudgeSelection(v as i32),
                ("set", Some(index), _) => Command::SetComponent { index, sigma: v },
                (_, Some(index), _) => Command::NudgeComponent { index, by: v },
                ("set", None, name) => Command::SetParameter {
                    name: s.param(name)?.name.clone(),
                    value: v,
                },
                (_, None, name) => Command::NudgeParameter {
                    name: s.param(name)?.name.clone(),
                    by: v,
                },
            }
        }
        "pin" | "unpin" => {
            let name = w
                .next()
                .ok_or_else(|| bad(line, "the measurement is missing", "e.g. `pin waist`"))?;
            Command::Pin {
                name: s.param(name)?.name.clone(),
                on: head == "pin",
            }
        }
        "reset" => Command::Reset,
        "random" => Command::Random {
            seed: match w.next() {
                Some(x) => x.parse().map_err(|_| {
                    bad(line, format!("{x:?} is not a seed"), "give a whole number")
                })?,
                None => s.revision(),
            },
        },
        "send" => Command::SendToBatch,
        "clear-batch" => Command::ClearBatch,
        "undo" => Command::Undo,
        "threshold" => Command::SetThreshold(number(line, w.next(), "the threshold")?),
        "rule" => Command::SetRule(crate::session::selection::parse(w.next(), w.next())?),
        "normalize" => {
            let names: Vec<&str> = w.by_ref().collect();
            let mut idx = Vec::new();
            for n in names.iter().filter(|n| **n != "all") {
                let i = s.example_index(n).ok_or_else(|| {
                    bad(
                        line,
                        format!("no example named {n:?}"),
                        "give names from the pipeline panel, or `all`",
                    )
                })?;
                idx.push(i);
            }
            Command::Run(Task::Normalize(idx))
        }
        "analyze" => Command::Run(Task::Analyze),
        "map" => Command::Run(Task::MapConstrained),
        "ga" => {
            let parameter = w
                .next()
                .ok_or_else(|| bad(line, "the measurement is missing", "e.g. `ga stature`"))?
                .to_string();
            let mut example = 0;
            let mut full = false;
            for x in w.by_ref() {
                if x == "full" {
                    full = true;
                    continue;
                }
                example = s
                    .database()
                    .and_then(|d| d.names().iter().position(|n| n == x))
                    .ok_or_else(|| {
                        bad(
                            line,
                            format!("no example {x:?} in the database"),
                            "give an analyzed example's name",
                        )
                    })?;
            }
            Command::Run(Task::MapGa {
                parameter,
                example,
                full,
            })
        }
        "save" => Command::Run(Task::Save),
        "export" => Command::Run(Task::Export(w.next().map(PathBuf::from))),
        "batch" => Command::Run(Task::Batch),
        "images" => {
            let name = w.next().ok_or_else(|| {
                bad(
                    line,
                    "the policy is missing",
                    "e.g. `images embed` (copy, embed or reference)",
                )
            })?;
            Command::SetImages(crate::io::glb::ImagePolicy::parse(
                name,
                &format!("command {line:?}"),
            )?)
        }
        "lm" => landmark(line, &mut w, s)?,
        "help" | "?" => Command::Help,
        other => {
            return Err(bad(
                line,
                format!("unknown command {other:?}"),
                "type `help` for the list",
            ));
        }
    };
    if let Some(extra) = w.next() {
        return Err(bad(
            line,
            format!("unexpected {extra:?}"),
            "see `help` for the form",
        ));
    }
    Ok(cmd)
}

/// `lm EXAMPLE set|rename|delete|detect|save ...`.
fn landmark<'a>(line: &str, w: &mut impl Iterator<Item = &'a str>, s: &Session) -> Result<Command> {
    let form = "e.g. `lm body_003 set l_elbow 4127` (see `help`)";
    let example = w
        .next()
        .ok_or_else(|| bad(line, "the example is missing", form))?;
    if s.example_index(example).is_none() {
        return Err(bad(
            line,
            format!("no example named {example:?}"),
            "give a name from the pipeline panel",
        ));
    }
    let mut word = |what: &str| {
        w.next()
            .map(str::to_string)
            .ok_or_else(|| bad(line, format!("{what} is missing"), form))
    };
    let edit = match word("what to do (set, rename, delete, detect, save)")?.as_str() {
        "set" => {
            let name = word("the landmark name")?;
            let first = word("the vertex (or X Y Z)")?;
            let to = match first.parse::<u32>() {
                Ok(v) => Spot::Vertex(v),
                Err(_) => {
                    let x = number(line, Some(&first), "X")?;
                    let y = number(line, w.next(), "Y")?;
                    let z = number(line, w.next(), "Z")?;
                    Spot::Near(crate::geom::Vec3::new(x, y, z))
                }
            };
            LandmarkEdit::Set { name, to }
        }
        "rename" => LandmarkEdit::Rename {
            from: word("the old name")?,
            to: word("the new name")?,
        },
        "delete" => LandmarkEdit::Delete {
            name: word("the name")?,
        },
        "detect" => LandmarkEdit::Detect,
        "save" => LandmarkEdit::Save,
        other => {
            return Err(bad(
                line,
                format!("unknown landmark edit {other:?}"),
                "use set, rename, delete, detect or save",
            ));
        }
    };
    Ok(Command::Landmark {
        example: example.to_string(),
        edit,
    })
}

/// The text form of a task (for the log).
pub(super) fn task_text(t: &Task) -> String {
    match t {
        Task::Normalize(v) if v.is_empty() => "normalize all".into(),
        Task::Normalize(v) => format!(
            "normalize {}",
            v.iter()
                .map(|i| format!("#{i}"))
                .collect::<Vec<_>>()
                .join(" ")
        ),
        Task::Analyze => "analyze".into(),
        Task::MapConstrained => "map".into(),
        Task::MapGa {
            parameter, full, ..
        } => {
            format!("ga {parameter}{}", if *full { " full" } else { "" })
        }
        Task::Save => "save".into(),
        Task::Export(Some(p)) => format!("export {}", p.display()),
        Task::Export(None) => "export".into(),
        Task::Batch => "batch".into(),
        Task::DetectLandmarks(name) => format!("lm {name} detect"),
    }
}
