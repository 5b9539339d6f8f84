//! What every registered function shares: the jail, the cancel token, the progress sink.

use super::ProgressSink;
use super::convert::{ScriptResult, core};
use super::sandbox::Jail;
use crate::job::{Cancel, Job};
use std::path::PathBuf;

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

    /// Stops with the cancellation when the token is set.
    ///
    /// # Errors
    /// The cancellation (not catchable).
    pub fn check(&self) -> ScriptResult<()> {
        core(self.job().check())
    }
}
