//! Background work: progress reports and a cancel token.
//!
//! Long core operations (normalize, analyze, map, batch) take a [`Job`] and call
//! [`Job::progress`] and [`Job::check`]; the CLI turns reports into a progress bar, the TUI
//! into its job panel, scripts into a progress line. The core itself never prints.

use crate::error::{Error, Result};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A shared flag that asks running work to stop.
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicBool>);

impl Cancel {
    /// A fresh, un-cancelled token.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every holder of this token to stop.
    pub fn cancel(&self) {
        self.0.store(true, Ordering::Relaxed);
    }

    /// Clears the flag so the token can be reused.
    pub fn reset(&self) {
        self.0.store(false, Ordering::Relaxed);
    }

    /// True once [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }
}

/// One progress report.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Units of work done.
    pub done: usize,
    /// Units of work in all (0 when unknown).
    pub total: usize,
    /// What is being done now.
    pub message: String,
}

impl Progress {
    /// `done / total` in [0, 1] (0 when the total is unknown).
    pub fn fraction(&self) -> f64 {
        if self.total == 0 {
            0.0
        } else {
            (self.done as f64 / self.total as f64).clamp(0.0, 1.0)
        }
    }
}

type Sink = dyn Fn(&Progress) + Send + Sync;

/// The handle long work receives: where to report progress and whether to stop.
#[derive(Clone, Default)]
pub struct Job {
    cancel: Cancel,
    sink: Option<Arc<Sink>>,
}

impl std::fmt::Debug for Job {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Job")
            .field("cancelled", &self.cancel.is_cancelled())
            .finish()
    }
}

impl Job {
    /// A job that reports nowhere and is never cancelled.
    pub fn silent() -> Self {
        Self::default()
    }

    /// A job reporting to `sink` and stopping when `cancel` is set.
    pub fn new(cancel: Cancel, sink: impl Fn(&Progress) + Send + Sync + 'static) -> Self {
        Job {
            cancel,
            sink: Some(Arc::new(sink)),
        }
    }

    /// A job with a cancel token and no progress sink.
    pub fn with_cancel(cancel: Cancel) -> Self {
        Job { cancel, sink: None }
    }

    /// The job's cancel token.
    pub fn cancel_token(&self) -> &Cancel {
        &self.cancel
    }

    /// Reports progress.
    pub fn progress(&self, done: usize, total: usize, message: impl Into<String>) {
        if let Some(s) = &self.sink {
            s(&Progress {
                done,
                total,
                message: message.into(),
            });
        }
    }

    /// Returns [`Error::Cancelled`] once the job was cancelled.
    ///
    /// # Errors
    /// [`Error::Cancelled`].
    pub fn check(&self) -> Result<()> {
        if self.cancel.is_cancelled() {
            Err(Error::Cancelled)
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn reports_and_cancels() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let s2 = seen.clone();
        let c = Cancel::new();
        let job = Job::new(c.clone(), move |p| s2.lock().unwrap().push(p.fraction()));
        job.progress(1, 4, "a");
        assert!(job.check().is_ok());
        c.cancel();
        assert!(matches!(job.check(), Err(Error::Cancelled)));
        assert_eq!(*seen.lock().unwrap(), vec![0.25]);
        Job::silent().progress(1, 2, "nothing happens");
    }
}
