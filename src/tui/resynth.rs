//! Live re-synthesis off the UI thread: slider commands run on a worker over a
//! [`Session::body_sandbox`] (the shared database and a copy of the body), and the new body comes
//! back through [`Session::adopt_body`]. The screen keeps drawing while a constrained solve runs
//! (a measurement slider on the 13k-vertex MakeHuman database takes tens of milliseconds).
//!
//! One worker at a time: moves made while it runs queue, and consecutive nudges of the same
//! slider merge into one (a held key costs one solve per frame, not one per key repeat).

use crate::command::Command;
use crate::session::Session;
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError, channel};
use std::time::Duration;

/// What one worker run gives back: the sandbox, and per command its text and its error.
type Done = (Session, Vec<(String, Option<String>)>);

/// The body worker.
#[derive(Default)]
pub struct Resynth {
    running: Option<Receiver<Done>>,
    queued: Vec<Command>,
}

/// `b` folded into `a` when both nudge the same slider.
fn merge(a: &mut Command, b: &Command) -> bool {
    match (a, b) {
        (Command::NudgeComponent { index, by }, Command::NudgeComponent { index: i2, by: by2 })
            if *index == *i2 =>
        {
            *by += by2;
            true
        }
        (Command::NudgeParameter { name, by }, Command::NudgeParameter { name: n2, by: by2 })
            if name == n2 =>
        {
            *by += by2;
            true
        }
        _ => false,
    }
}

impl Resynth {
    /// True while a worker runs or moves wait.
    pub fn busy(&self) -> bool {
        self.running.is_some() || !self.queued.is_empty()
    }

    /// Queues a body command and starts a worker when none runs.
    pub fn push(&mut self, cmd: Command, session: &Session) {
        let merged = self.queued.last_mut().is_some_and(|last| merge(last, &cmd));
        if !merged {
            self.queued.push(cmd);
        }
        if self.running.is_none() {
            self.start(session);
        }
    }

    fn start(&mut self, session: &Session) {
        let cmds = std::mem::take(&mut self.queued);
        if cmds.is_empty() {
            return;
        }
        let mut sandbox = session.body_sandbox();
        let (tx, rx) = channel();
        let work = move || {
            let results = cmds
                .into_iter()
                .map(|c| {
                    let text = c.to_string();
                    (text, sandbox.apply(c).err().map(|e| e.to_string()))
                })
                .collect();
            let _ = tx.send((sandbox, results));
        };
        if std::thread::Builder::new()
            .name("populace-resynth".into())
            .spawn(work)
            .is_ok()
        {
            self.running = Some(rx);
        }
    }

    /// The finished run, if any; `wait` blocks up to that long for a running one. Adopt its
    /// body, then [`Resynth::resume`] starts the moves queued meanwhile.
    pub fn finished(&mut self, wait: Duration) -> Option<Done> {
        let rx = self.running.as_ref()?;
        let got = if wait.is_zero() {
            match rx.try_recv() {
                Ok(d) => Some(d),
                Err(TryRecvError::Empty) => return None,
                Err(TryRecvError::Disconnected) => None,
            }
        } else {
            match rx.recv_timeout(wait) {
                Ok(d) => Some(d),
                Err(RecvTimeoutError::Timeout) => return None,
                Err(RecvTimeoutError::Disconnected) => None,
            }
        };
        self.running = None;
        got
    }

    /// Starts the queued moves on the session as it is now, when no worker runs.
    pub fn resume(&mut self, session: &Session) {
        if self.running.is_none() {
            self.start(session);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nudges_of_one_slider_merge() {
        let mut a = Command::NudgeComponent { index: 1, by: 0.1 };
        assert!(merge(
            &mut a,
            &Command::NudgeComponent { index: 1, by: 0.2 }
        ));
        assert!(matches!(a, Command::NudgeComponent { index: 1, by } if (by - 0.3).abs() < 1e-12));
        assert!(!merge(
            &mut a,
            &Command::NudgeComponent { index: 2, by: 0.2 }
        ));
        assert!(!merge(&mut a, &Command::Reset));
        let mut p = Command::NudgeParameter {
            name: "stature".into(),
            by: 1.0,
        };
        assert!(merge(
            &mut p,
            &Command::NudgeParameter {
                name: "stature".into(),
                by: 1.0
            }
        ));
        assert!(!merge(
            &mut p,
            &Command::NudgeParameter {
                name: "waist".into(),
                by: 1.0
            }
        ));
    }
}
