//! What every registered function shares: the jail, the cancel token, the progress sink.

use super::ProgressSink;
use super::convert::{ScriptResult, core};
use super::sandbox::Jail;
use crate::io;
use crate::job::{Cancel, Job};
use crate::model::Model;
use std::path::{Path, PathBuf};

/// The engine's shared state.
pub struct Ctx {
    /// Where file functions may go.
    pub jail: Jail,
    /// The script's cancel token.
    pub cancel: Cancel,
    /// Where progress goes.
    pub progress: Option<ProgressSink>,
}

impl Ctx {
    /// A job for a long core call: the script's cancel token and progress sink.
    pub fn job(&self) -> Job {
        match &self.progress {
            Some(s) => {
                let s = s.clone();
                Job::new(self.cancel.clone(), move |p| s(p))
            }
            None => Job::with_cancel(self.cancel.clone()),
        }
    }

    /// A path inside the jail.
    ///
    /// # Errors
    /// The jail's refusal, as a catchable script error.
    pub fn path(&self, p: &str) -> ScriptResult<PathBuf> {
        core(self.jail.resolve(p))
    }

    /// Loads the model at `p`, opening only files inside the jail: the model itself (a folder's
    /// entry may be a link out of it), the files its glTF buffers name and its sidecar.
    ///
    /// # Errors
    /// The load's error or the jail's refusal, as a catchable script error.
    pub fn load(&self, p: &Path) -> ScriptResult<Model> {
        core(io::load_confined(p, &|f| self.jail.confine(f)))
    }

    /// Stops with the cancellation when the token is set.
    ///
    /// # Errors
    /// The cancellation (not catchable).
    pub fn check(&self) -> ScriptResult<()> {
        core(self.job().check())
    }
}
