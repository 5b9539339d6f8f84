//! Between core values and script values: errors, numbers, arrays, JSON, option maps.

use crate::error::Error;
use crate::geom::{Real, Vec3};
use rhai::{Array, Dynamic, EvalAltResult, Map, Position};
use std::collections::BTreeMap;

/// What a registered function returns.
pub type ScriptResult<T> = Result<T, Box<EvalAltResult>>;

/// A core error as a script error: catchable (`try { } catch (e)`, `e` is the core's message),
/// except [`Error::Cancelled`], which ends the script.
pub fn core_error(e: Error) -> Box<EvalAltResult> {
    match e {
        Error::Cancelled => {
            EvalAltResult::ErrorTerminated("cancelled".into(), Position::NONE).into()
        }
        other => EvalAltResult::ErrorRuntime(other.to_string().into(), Position::NONE).into(),
    }
}

/// Sets the position of an error that has none.
pub trait WithPos {
    /// The error at `pos`.
    fn with_pos(self, pos: Position) -> Self;
}

impl WithPos for Box<EvalAltResult> {
    fn with_pos(mut self, pos: Position) -> Self {
        if self.position().is_none() {
            self.set_position(pos);
        }
        self
    }
}

/// A core result as a script result.
pub fn core<T>(r: crate::Result<T>) -> ScriptResult<T> {
    r.map_err(core_error)
}

/// A script-argument error in the core's style (context, what, what to do).
pub fn invalid(
    context: impl Into<String>,
    msg: impl Into<String>,
    hint: impl Into<String>,
) -> Box<EvalAltResult> {
    core_error(Error::invalid(context, msg, hint))
}

/// A number from an int or a float.
pub fn number(v: &Dynamic) -> Option<Real> {
    v.as_float()
        .ok()
        .or_else(|| v.as_int().ok().map(|i| i as Real))
}

/// A finite number argument (int or float).
///
/// # Errors
/// Naming `what` when it is not a finite number.
pub fn num(v: &Dynamic, what: &str) -> ScriptResult<Real> {
    number(v).filter(|x| x.is_finite()).ok_or_else(|| {
        invalid(
            what,
            format!("is {} ({v}), not a finite number", v.type_name()),
            "pass a number",
        )
    })
}

/// An array of numbers as floats.
///
/// # Errors
/// Naming `what` and the first element that is not a number.
pub fn floats(a: &Array, what: &str) -> ScriptResult<Vec<Real>> {
    a.iter()
        .enumerate()
        .map(|(i, v)| {
            number(v).filter(|x| x.is_finite()).ok_or_else(|| {
                invalid(
                    what,
                    format!(
                        "element {i} is {} ({v}), not a finite number",
                        v.type_name()
                    ),
                    "pass an array of numbers, e.g. [0.5, -1.0, 0.0]",
                )
            })
        })
        .collect()
}

/// Floats as an array.
pub fn float_array(v: &[Real]) -> Array {
    v.iter().map(|&x| Dynamic::from_float(x)).collect()
}

/// A point as `[x, y, z]`.
pub fn point(p: &Vec3) -> Dynamic {
    Dynamic::from_array(float_array(&[p.x, p.y, p.z]))
}

/// A name -> number map.
pub fn number_map(m: &BTreeMap<String, Real>) -> Map {
    m.iter()
        .map(|(k, v)| (k.as_str().into(), Dynamic::from_float(*v)))
        .collect()
}

/// A script map of numbers as name -> number.
///
/// # Errors
/// Naming the key whose value is not a number.
pub fn params(m: &Map, what: &str) -> ScriptResult<BTreeMap<String, Real>> {
    m.iter()
        .map(|(k, v)| {
            number(v)
                .filter(|x| x.is_finite())
                .map(|x| (k.to_string(), x))
                .ok_or_else(|| {
                    invalid(
                        format!("{what} {k:?}"),
                        format!("is {} ({v}), not a finite number", v.type_name()),
                        "give every parameter a number, e.g. #{stature: 182.0}",
                    )
                })
        })
        .collect()
}

/// A JSON value as a script value (objects become maps, arrays arrays).
pub fn json(v: &serde_json::Value) -> Dynamic {
    use serde_json::Value as J;
    match v {
        J::Null => Dynamic::UNIT,
        J::Bool(b) => Dynamic::from_bool(*b),
        J::Number(n) => match n.as_i64() {
            Some(i) => Dynamic::from_int(i),
            None => Dynamic::from_float(n.as_f64().unwrap_or(Real::NAN)),
        },
        J::String(s) => Dynamic::from(s.clone()),
        J::Array(a) => Dynamic::from_array(a.iter().map(json).collect()),
        J::Object(o) => Dynamic::from_map(
            o.iter()
                .map(|(k, v)| (k.as_str().into(), json(v)))
                .collect(),
        ),
    }
}

/// Any serializable value as a script value.
pub fn to_script<T: serde::Serialize>(t: &T) -> Dynamic {
    serde_json::to_value(t).map_or(Dynamic::UNIT, |v| json(&v))
}

/// Reads an option map, refusing keys it does not know (a misspelt option is an error, not
/// silently ignored).
pub struct Opts<'a> {
    map: &'a Map,
    what: &'static str,
    known: Vec<&'static str>,
}

impl<'a> Opts<'a> {
    /// Options of function `what`.
    pub fn new(map: &'a Map, what: &'static str) -> Self {
        Opts {
            map,
            what,
            known: Vec::new(),
        }
    }

    fn get(&mut self, key: &'static str) -> Option<&'a Dynamic> {
        self.known.push(key);
        self.map.get(key)
    }

    fn bad(&self, key: &str, v: &Dynamic, want: &str) -> Box<EvalAltResult> {
        invalid(
            format!("{} option {key:?}", self.what),
            format!("is {} ({v}), not {want}", v.type_name()),
            format!("give {key} as {want}"),
        )
    }

    /// A number option.
    pub fn f64(&mut self, key: &'static str) -> ScriptResult<Option<Real>> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => number(v)
                .filter(|x| x.is_finite())
                .map(Some)
                .ok_or_else(|| self.bad(key, v, "a finite number")),
        }
    }

    /// A non-negative whole-number option.
    pub fn usize(&mut self, key: &'static str) -> ScriptResult<Option<usize>> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => v
                .as_int()
                .ok()
                .and_then(|i| usize::try_from(i).ok())
                .map(Some)
                .ok_or_else(|| self.bad(key, v, "a whole number >= 0")),
        }
    }

    /// A boolean option.
    pub fn bool(&mut self, key: &'static str) -> ScriptResult<Option<bool>> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => v
                .as_bool()
                .map(Some)
                .map_err(|_| self.bad(key, v, "true or false")),
        }
    }

    /// A string option.
    pub fn string(&mut self, key: &'static str) -> ScriptResult<Option<String>> {
        match self.get(key) {
            None => Ok(None),
            Some(v) => v
                .clone()
                .into_string()
                .map(Some)
                .map_err(|_| self.bad(key, v, "a string")),
        }
    }

    /// Any value.
    pub fn value(&mut self, key: &'static str) -> Option<&'a Dynamic> {
        self.get(key)
    }

    /// Fails on a key no getter asked for.
    ///
    /// # Errors
    /// Naming the unknown key and listing the known ones.
    pub fn finish(self) -> ScriptResult<()> {
        match self.map.keys().find(|k| !self.known.contains(&k.as_str())) {
            None => Ok(()),
            Some(k) => Err(invalid(
                format!("{} option {k:?}", self.what),
                "is not an option of this function",
                format!("known options: {}", self.known.join(", ")),
            )),
        }
    }
}
