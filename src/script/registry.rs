//! Registration that documents itself: every script function goes through [`Api`], which
//! records its signature (types from the Rust function, names given here) and its help, so
//! `help`, `help("name")` and `docs/scripting.md` come from the registration itself.

use rhai::{Engine, FuncRegistration, RhaiNativeFunc, Variant};
use std::fmt::Write as _;
use std::sync::Arc;

/// One registered function.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FnDoc {
    /// The section of the reference it is listed under.
    pub section: &'static str,
    /// The name scripts call (a getter shows as `Type.property`).
    pub name: String,
    /// The signature, e.g. `load(path: string) -> Model`.
    pub signature: String,
    /// What it does (Markdown, one paragraph).
    pub doc: String,
}

/// Registers functions into an engine and records their documentation.
pub struct Api<'e> {
    engine: &'e mut Engine,
    docs: Vec<FnDoc>,
    section: &'static str,
}

impl<'e> Api<'e> {
    /// Starts registering into `engine`.
    pub fn new(engine: &'e mut Engine) -> Self {
        Api {
            engine,
            docs: Vec::new(),
            section: "General",
        }
    }

    /// The engine (for registering types).
    pub fn engine(&mut self) -> &mut Engine {
        self.engine
    }

    /// Functions registered from now on are listed under `name`.
    pub fn section(&mut self, name: &'static str) {
        self.section = name;
    }

    /// Registers `f` as `name(params...)` with help text `doc`. A first parameter of type
    /// `&mut T` makes it callable as a method, `x.name(...)`.
    pub fn func<A: 'static, const N: usize, const X: bool, R, const F: bool, FUNC>(
        &mut self,
        name: &str,
        params: [&str; N],
        doc: &str,
        f: FUNC,
    ) where
        R: Variant + Clone,
        FUNC: RhaiNativeFunc<A, N, X, R, F> + Send + Sync + 'static,
    {
        let types = FUNC::param_names();
        let ret = self.display(FUNC::return_type_name());
        let mut info: Vec<String> = params
            .iter()
            .zip(types)
            .map(|(n, t)| {
                // `name: type` overrides the Rust type (a `Dynamic` taking any number).
                if n.contains(':') {
                    n.to_string()
                } else {
                    format!("{n}: {}", self.display(t))
                }
            })
            .collect();
        let signature = format!(
            "{name}({}){}",
            info.join(", "),
            if ret.is_empty() {
                String::new()
            } else {
                format!(" -> {ret}")
            }
        );
        info.push(ret);
        FuncRegistration::new(name)
            .with_params_info(info)
            .with_comments([format!("/// {doc}")])
            .register_into_engine(self.engine, f);
        self.docs.push(FnDoc {
            section: self.section,
            name: name.to_string(),
            signature,
            doc: doc.to_string(),
        });
    }

    /// Registers a read-only property `prop` of the script type `T` (shown as `ty`).
    pub fn getter<T: Variant + Clone, R: Variant + Clone>(
        &mut self,
        ty: &str,
        prop: &str,
        doc: &str,
        f: impl Fn(&mut T) -> R + Send + Sync + 'static,
    ) {
        let ret = self.display(std::any::type_name::<R>());
        self.engine.register_get(prop, f);
        self.docs.push(FnDoc {
            section: self.section,
            name: format!("{ty}.{prop}"),
            signature: format!("{ty}.{prop} -> {ret}"),
            doc: doc.to_string(),
        });
    }

    /// Records a function registered by other means (`help`, which needs the finished list).
    pub fn record(&mut self, name: &str, signature: &str, doc: &str) {
        self.docs.push(FnDoc {
            section: self.section,
            name: name.to_string(),
            signature: signature.to_string(),
            doc: doc.to_string(),
        });
    }

    /// The documentation of everything registered.
    pub fn finish(self) -> Arc<Vec<FnDoc>> {
        Arc::new(self.docs)
    }

    /// A Rust type name as scripts know it.
    fn display(&self, rust: &str) -> String {
        let t = rust.trim().trim_start_matches("&mut ").trim();
        let t = match t
            .strip_prefix("core::result::Result<")
            .and_then(|s| s.rsplit_once(", alloc::boxed::Box<"))
        {
            Some((inner, _)) => inner.trim(),
            None => t,
        };
        match t {
            "()" => String::new(),
            "i64" => "int".into(),
            "f64" => "float".into(),
            "bool" => "bool".into(),
            "rhai::types::dynamic::Dynamic" => "any".into(),
            "alloc::string::String" | "&str" => "string".into(),
            other => self.engine.map_type_name(other).to_string(),
        }
    }
}

/// The help of the REPL and the console: every function's signature by section
/// (`name = None`), or the signatures and help of the functions called `name`.
pub fn help_text(docs: &[FnDoc], name: Option<&str>) -> String {
    let mut s = String::new();
    match name {
        None => {
            let mut section = "";
            for d in docs {
                if d.section != section {
                    section = d.section;
                    let _ = writeln!(s, "{section}:");
                }
                let _ = writeln!(s, "  {}", d.signature);
            }
            s.push_str("help(\"name\") shows what a function does.\n");
        }
        Some(n) => {
            let hits: Vec<&FnDoc> = docs
                .iter()
                .filter(|d| d.name == n || d.name.ends_with(&format!(".{n}")))
                .collect();
            if hits.is_empty() {
                let near: Vec<&str> = docs
                    .iter()
                    .map(|d| d.name.as_str())
                    .filter(|d| d.contains(n) || n.contains(*d))
                    .collect();
                let _ = writeln!(
                    s,
                    "no function {n:?}{}; help() lists them all",
                    if near.is_empty() {
                        String::new()
                    } else {
                        format!(" (did you mean {}?)", near.join(", "))
                    }
                );
            }
            for d in hits {
                let _ = writeln!(s, "{}\n    {}", d.signature, d.doc);
            }
        }
    }
    s
}

/// The script API reference (`docs/scripting.md`), from the registration.
pub fn reference_markdown(docs: &[FnDoc]) -> String {
    let mut s = String::from(
        "# Script API reference\n\n\
         Generated from the registration in `src/script/` (`populace run --api-docs` prints it;\n\
         a test fails when this file is stale). Run scripts with `populace run SCRIPT.rhai [-- args]`\n\
         or type them into `populace repl`; `help()` and `help(\"name\")` show the same text.\n\n\
         Types: `Model` (a mesh with its rig, clips and landmarks), `Db` (a PCA database with\n\
         its mappings), `int`, `float`, `string`, `array`, `map` (`#{key: value}`), `any`.\n\
         Lengths are in cm, masses in kg, volumes in L; coordinates `y` are PCA coordinates.\n\
         Errors from populace are catchable: `try { load(\"x.obj\") } catch (e) { print(e) }`.\n\
         Paths are relative to the working directory and must stay inside it (or inside a\n\
         folder given with `--allow-path`).\n",
    );
    let mut section = "";
    for d in docs {
        if d.section != section {
            section = d.section;
            let _ = write!(s, "\n## {section}\n\n");
        }
        let _ = writeln!(s, "- `{}`  \n  {}", d.signature, d.doc);
    }
    s
}
