//! The landmarks sidecar `NAME.landmarks.json`, format `landmarks/1`.
//!
//! ```json
//! { "format": "landmarks/1", "units": "m", "up": "+y", "front": "+z",
//!   "landmarks": { "head_top": {"vertex": 881}, "l_elbow": {"point": [0.31, 1.12, -0.05]} },
//!   "contours":  { "waist": {"vertices": [12, 13, 40]}, "l_knee": {"points": [[0.1, 0.5, 0.02]]} },
//!   "annotations": { "weight": 0.61 } }
//! ```
//! Errors carry the JSON pointer of the offending element. `units` may be `m`, `cm` or `mm`;
//! points are converted to metres on reading and always written in metres.

use super::{read_bounded, write_atomic};
use crate::error::{Error, Location, Result};
use crate::geom::Vec3;
use crate::landmarks::{Anchor, Contour, Landmarks};
use serde_json::{Map, Value, json};
use std::path::Path;

/// The format tag this version reads and writes.
pub const FORMAT: &str = "landmarks/1";
/// Largest sidecar read (bytes).
pub const MAX_SIDECAR_BYTES: u64 = 64 << 20;

/// Reads a sidecar file.
///
/// # Errors
/// [`Error::Io`], or [`Error::Format`] with the JSON pointer of the bad element (wrong format
/// version, a landmark that is neither a vertex nor a point, a contour with fewer than 3
/// members, a non-finite number).
pub fn read(path: &Path) -> Result<Landmarks> {
    let bytes = read_bounded(path, MAX_SIDECAR_BYTES)?;
    parse(&bytes, path)
}

/// Parses sidecar JSON; `path` labels errors.
///
/// # Errors
/// As [`read`].
pub fn parse(bytes: &[u8], path: &Path) -> Result<Landmarks> {
    let v: Value = serde_json::from_slice(bytes).map_err(|e| {
        Error::format(
            path,
            Location::Line(e.line()),
            format!("not valid JSON: {e}"),
            "fix the JSON syntax (a trailing comma? an unclosed bracket?)",
        )
    })?;
    let bad = |ptr: &str, msg: String, hint: &str| {
        Error::format(path, Location::Pointer(ptr.to_string()), msg, hint)
    };
    let Value::Object(top) = v else {
        return Err(bad(
            "",
            "the top level is not a JSON object".into(),
            "write the sidecar as { \"format\": \"landmarks/1\", ... }",
        ));
    };
    match top.get("format") {
        Some(Value::String(f)) if f == FORMAT => {}
        Some(Value::String(f)) => {
            return Err(bad(
                "/format",
                format!("unknown landmarks format version {f:?}"),
                "this populace reads \"landmarks/1\"; convert the file or upgrade populace",
            ));
        }
        _ => {
            return Err(bad(
                "/format",
                "missing or non-string \"format\"".into(),
                "add \"format\": \"landmarks/1\" at the top level",
            ));
        }
    }
    let scale = match top.get("units") {
        None => 1.0,
        Some(Value::String(u)) if u == "m" => 1.0,
        Some(Value::String(u)) if u == "cm" => 0.01,
        Some(Value::String(u)) if u == "mm" => 0.001,
        Some(other) => {
            return Err(bad(
                "/units",
                format!("unknown units {other}"),
                "use \"m\", \"cm\" or \"mm\"",
            ));
        }
    };
    let point = |ptr: &str, v: &Value| -> Result<Vec3> {
        let arr = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
            bad(
                ptr,
                format!("expected [x, y, z], found {v}"),
                "write the point as three numbers",
            )
        })?;
        let mut p = [0.0; 3];
        for (k, c) in arr.iter().enumerate() {
            p[k] = c.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                bad(
                    &format!("{ptr}/{k}"),
                    format!("{c} is not a finite number"),
                    "write a number",
                )
            })? * scale;
        }
        Ok(Vec3::new(p[0], p[1], p[2]))
    };
    let index = |ptr: &str, v: &Value| -> Result<u32> {
        v.as_u64()
            .filter(|&i| i <= u32::MAX as u64)
            .map(|i| i as u32)
            .ok_or_else(|| {
                bad(
                    ptr,
                    format!("{v} is not a vertex index"),
                    "vertex indices are 0-based whole numbers",
                )
            })
    };
    let section = |name: &str| -> Result<Option<&Map<String, Value>>> {
        match top.get(name) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Object(m)) => Ok(Some(m)),
            Some(_) => Err(bad(
                &format!("/{name}"),
                format!("\"{name}\" is not an object"),
                "write it as { \"name\": ... }",
            )),
        }
    };
    let mut out = Landmarks::default();
    if let Some(m) = section("landmarks")? {
        for (name, v) in m {
            let ptr = format!("/landmarks/{}", escape(name));
            let a = match (v.get("vertex"), v.get("point")) {
                (Some(i), None) => Anchor::Vertex(index(&format!("{ptr}/vertex"), i)?),
                (None, Some(p)) => Anchor::Point(point(&format!("{ptr}/point"), p)?),
                _ => {
                    return Err(bad(
                        &ptr,
                        format!("landmark {name:?} needs exactly one of \"vertex\" or \"point\""),
                        "write {\"vertex\": 12} or {\"point\": [x, y, z]}",
                    ));
                }
            };
            out.landmarks.insert(name.clone(), a);
        }
    }
    if let Some(m) = section("contours")? {
        for (name, v) in m {
            let ptr = format!("/contours/{}", escape(name));
            let c = match (v.get("vertices"), v.get("points")) {
                (Some(Value::Array(a)), None) => Contour::Vertices(
                    a.iter()
                        .enumerate()
                        .map(|(k, i)| index(&format!("{ptr}/vertices/{k}"), i))
                        .collect::<Result<_>>()?,
                ),
                (None, Some(Value::Array(a))) => Contour::Points(
                    a.iter()
                        .enumerate()
                        .map(|(k, p)| point(&format!("{ptr}/points/{k}"), p))
                        .collect::<Result<_>>()?,
                ),
                _ => {
                    return Err(bad(
                        &ptr,
                        format!(
                            "contour {name:?} needs exactly one array \"vertices\" or \"points\""
                        ),
                        "write {\"vertices\": [1, 2, 3]} or {\"points\": [[x, y, z], ...]}",
                    ));
                }
            };
            if c.len() < 3 {
                return Err(bad(
                    &ptr,
                    format!(
                        "contour {name:?} has {} members; a contour needs at least 3",
                        c.len()
                    ),
                    "add members around the limb or remove the contour",
                ));
            }
            out.contours.insert(name.clone(), c);
        }
    }
    if let Some(m) = section("annotations")? {
        for (name, v) in m {
            let x = v.as_f64().filter(|x| x.is_finite()).ok_or_else(|| {
                bad(
                    &format!("/annotations/{}", escape(name)),
                    format!("annotation {name:?} is {v}, not a number"),
                    "annotations are numbers, usually in [0, 1]",
                )
            })?;
            out.annotations.insert(name.clone(), x);
        }
    }
    for (k, v) in &top {
        if !matches!(
            k.as_str(),
            "format" | "units" | "landmarks" | "contours" | "annotations"
        ) {
            out.extra.insert(k.clone(), v.clone());
        }
    }
    Ok(out)
}

/// RFC 6901 escaping of one pointer segment.
fn escape(s: &str) -> String {
    s.replace('~', "~0").replace('/', "~1")
}

/// The sidecar JSON of `lm` (pretty-printed, metres).
pub fn to_string(lm: &Landmarks) -> String {
    let p = |v: &Vec3| json!([v.x, v.y, v.z]);
    let mut top = Map::new();
    top.insert("format".into(), json!(FORMAT));
    top.insert("units".into(), json!("m"));
    for (k, v) in &lm.extra {
        top.insert(k.clone(), v.clone());
    }
    top.entry("up").or_insert(json!("+y"));
    top.entry("front").or_insert(json!("+z"));
    let landmarks: Map<String, Value> = lm
        .landmarks
        .iter()
        .map(|(n, a)| {
            let v = match a {
                Anchor::Vertex(i) => json!({ "vertex": i }),
                Anchor::Point(q) => json!({ "point": p(q) }),
            };
            (n.clone(), v)
        })
        .collect();
    let contours: Map<String, Value> = lm
        .contours
        .iter()
        .map(|(n, c)| {
            let v = match c {
                Contour::Vertices(v) => json!({ "vertices": v }),
                Contour::Points(ps) => json!({ "points": ps.iter().map(p).collect::<Vec<_>>() }),
            };
            (n.clone(), v)
        })
        .collect();
    top.insert("landmarks".into(), Value::Object(landmarks));
    top.insert("contours".into(), Value::Object(contours));
    top.insert("annotations".into(), json!(lm.annotations));
    let mut s = serde_json::to_string_pretty(&Value::Object(top)).unwrap_or_default();
    s.push('\n');
    s
}

/// Writes a sidecar atomically.
///
/// # Errors
/// [`Error::Io`].
pub fn write(path: &Path, lm: &Landmarks) -> Result<()> {
    write_atomic(path, to_string(lm).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(s: &str) -> Result<Landmarks> {
        parse(s.as_bytes(), Path::new("x.landmarks.json"))
    }

    #[test]
    fn reads_the_documented_example_and_round_trips() {
        let text = r#"{ "format": "landmarks/1", "units": "m", "up": "+y", "front": "+z", "license": "CC0",
          "landmarks": { "head_top": {"vertex": 881}, "l_elbow": {"point": [0.31, 1.12, -0.05]} },
          "contours":  { "waist": {"vertices": [12, 13, 40]}, "l_knee": {"points": [[0.1, 0.5, 0.02], [0,0,0], [1,1,1]]} },
          "annotations": { "weight": 0.61, "muscle": 0.54 } }"#;
        let l = p(text).unwrap();
        assert_eq!(l.landmarks["head_top"], Anchor::Vertex(881));
        assert_eq!(l.contours["waist"], Contour::Vertices(vec![12, 13, 40]));
        assert_eq!(l.annotations["muscle"], 0.54);
        assert_eq!(l.extra["license"], json!("CC0"));
        assert_eq!(p(&to_string(&l)).unwrap(), l);
    }

    #[test]
    fn errors_carry_pointers() {
        let e = p(r#"{"format": "landmarks/2"}"#).unwrap_err().to_string();
        assert!(
            e.contains("(at /format)") && e.contains("unknown landmarks format version"),
            "{e}"
        );
        let e = p(r#"{"format": "landmarks/1", "contours": {"neck": {"vertices": [1, 2]}}}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("(at /contours/neck)") && e.contains("at least 3"),
            "{e}"
        );
        let e = p(r#"{"format": "landmarks/1", "landmarks": {"a": {"point": [1, "x", 2]}}}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("/landmarks/a/point/1"), "{e}");
        let e = p("{\"format\": \n").unwrap_err().to_string();
        assert!(e.contains("x.landmarks.json:2: not valid JSON"), "{e}");
    }

    #[test]
    fn deep_nesting_is_refused_not_overflowed() {
        let s = format!("{}{}", "[".repeat(10_000), "]".repeat(10_000));
        assert!(p(&s).is_err());
    }

    #[test]
    fn centimetres_convert() {
        let l = p(r#"{"format": "landmarks/1", "units": "cm", "landmarks": {"a": {"point": [100, 0, 0]}}}"#).unwrap();
        assert_eq!(l.landmarks["a"], Anchor::Point(Vec3::new(1.0, 0.0, 0.0)));
    }
}
