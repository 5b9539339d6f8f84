//! The path jail and the module resolver used with `--allow-import`.

use super::convert::WithPos;
use crate::error::{Error, Result};
use rhai::module_resolvers::FileModuleResolver;
use rhai::{Engine, EvalAltResult, Module, ModuleResolver, Position};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;

/// The folders a script's file functions may use: the working directory and the allowed
/// paths, compared after following symbolic links.
#[derive(Debug, Clone)]
pub struct Jail {
    base: PathBuf,
    roots: Vec<PathBuf>,
}

impl Jail {
    /// A jail rooted at `root` (where relative paths start) also allowing `allowed`.
    ///
    /// # Errors
    /// [`Error::Io`] when a folder does not exist.
    pub fn new(root: &Path, allowed: &[PathBuf]) -> Result<Jail> {
        let base = std::fs::canonicalize(root).map_err(|e| Error::io(root, e))?;
        let mut roots = vec![base.clone()];
        for a in allowed {
            let p = if a.is_absolute() {
                a.clone()
            } else {
                base.join(a)
            };
            roots.push(std::fs::canonicalize(&p).map_err(|e| Error::io(a, e))?);
        }
        Ok(Jail { base, roots })
    }

    /// The working directory (canonical).
    pub fn base(&self) -> &Path {
        &self.base
    }

    /// The path a script means by `path`, if it lies inside the jail.
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the path and the allowed folders when it lies outside.
    pub fn resolve(&self, path: &str) -> Result<PathBuf> {
        self.confine(Path::new(path))
    }

    /// [`Jail::resolve`] for a path that is not a script's string: a file that a loaded file
    /// names (a glTF buffer, a sidecar), or a folder's entry, checked before it is opened.
    ///
    /// # Errors
    /// As [`Jail::resolve`].
    pub fn confine(&self, given: &Path) -> Result<PathBuf> {
        let joined = if given.is_absolute() {
            given.to_path_buf()
        } else {
            self.base.join(given)
        };
        let lexical = normalize(&joined);
        let real = real_path(&lexical);
        if self.roots.iter().any(|r| real.starts_with(r)) {
            Ok(lexical)
        } else {
            Err(Error::invalid(
                format!("path {:?}", given.display().to_string()),
                format!(
                    "is outside the folders this script may use ({})",
                    self.roots
                        .iter()
                        .map(|r| r.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                "use a path inside the working directory, or allow the folder with --allow-path DIR",
            ))
        }
    }
}

/// `a/./b/../c` -> `a/c`, without touching the file system.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// The path with symbolic links resolved in its longest existing prefix (the rest does not
/// exist yet, so it holds no links).
fn real_path(p: &Path) -> PathBuf {
    let mut existing = p.to_path_buf();
    let mut rest = Vec::new();
    loop {
        if let Ok(c) = std::fs::canonicalize(&existing) {
            let mut out = c;
            for r in rest.iter().rev() {
                out.push(r);
            }
            return out;
        }
        match (
            existing.file_name().map(|n| n.to_os_string()),
            existing.parent(),
        ) {
            (Some(name), Some(parent)) => {
                rest.push(name);
                existing = parent.to_path_buf();
            }
            _ => return p.to_path_buf(),
        }
    }
}

/// Resolves `import "name"` to `name.rhai` inside the jail only.
struct JailedResolver {
    jail: Jail,
    files: FileModuleResolver,
}

impl ModuleResolver for JailedResolver {
    fn resolve(
        &self,
        engine: &Engine,
        _source: Option<&str>,
        path: &str,
        pos: Position,
    ) -> std::result::Result<Arc<Module>, Box<EvalAltResult>> {
        let file = self
            .jail
            .resolve(&format!("{path}.rhai"))
            .map_err(|e| super::convert::core_error(e).with_pos(pos))?;
        let stem = file.with_extension("");
        self.files
            .resolve(engine, None, &stem.to_string_lossy(), pos)
    }
}

/// The module resolver of an engine allowed to import: `.rhai` files inside the jail.
pub fn resolver(jail: &Jail) -> impl ModuleResolver + use<> {
    JailedResolver {
        jail: jail.clone(),
        files: FileModuleResolver::new_with_path(jail.base()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_outside_the_jail_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let inside = dir.path().join("work");
        std::fs::create_dir_all(inside.join("sub")).unwrap();
        let other = dir.path().join("data");
        std::fs::create_dir_all(&other).unwrap();
        let j = Jail::new(&inside, &[]).unwrap();
        assert!(
            j.resolve("sub/new.obj")
                .unwrap()
                .ends_with("work/sub/new.obj")
        );
        assert!(j.resolve("a/../b.obj").is_ok());
        assert!(j.resolve("../data/x.obj").is_err());
        assert!(j.resolve("/etc/passwd").is_err());
        assert!(j.resolve("sub/../../data").is_err());
        let msg = j.resolve("../data/x.obj").unwrap_err().to_string();
        assert!(msg.contains("--allow-path"), "{msg}");
        // A link inside the jail pointing out of it is followed, then refused.
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&other, inside.join("link")).unwrap();
            assert!(j.resolve("link/x.obj").is_err());
            let j2 = Jail::new(&inside, std::slice::from_ref(&other)).unwrap();
            assert!(j2.resolve("link/x.obj").is_ok());
            assert!(j2.resolve("../data/y.obj").is_ok());
        }
    }
}
