//! Background jobs: each [`Work`] runs on its own std thread with a cancel token; progress and
//! the outcome come back over a channel as [`Command`]s for the session. The UI thread only
//! drains the channel, so it never waits on a fit, a PCA or a GA.

use crate::command::Command;
use crate::job::{Cancel, Job, Progress};
use crate::session::task::{Task, Work};
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::{Duration, Instant};

enum Msg {
    Progress(u64, Progress),
    Done(u64, Command),
}

/// A job that is running.
#[derive(Debug, Clone)]
pub struct Running {
    /// Its id.
    pub id: u64,
    /// What it does.
    pub task: Task,
    /// Its last progress.
    pub progress: Progress,
    /// When it started.
    pub started: Instant,
    cancel: Cancel,
}

impl Running {
    /// Time left, extrapolated from the progress so far (unknown until some is made).
    pub fn eta(&self, now: Instant) -> Option<Duration> {
        let f = self.progress.fraction();
        if f <= 0.0 || f >= 1.0 {
            return None;
        }
        let spent = now.saturating_duration_since(self.started).as_secs_f64();
        Some(Duration::from_secs_f64(spent * (1.0 - f) / f))
    }
}

/// The job runner.
pub struct Jobs {
    tx: Sender<Msg>,
    rx: Receiver<Msg>,
    running: Vec<Running>,
    next: u64,
    inline: bool,
}

impl Jobs {
    /// Jobs on worker threads.
    pub fn threaded() -> Jobs {
        let (tx, rx) = channel();
        Jobs {
            tx,
            rx,
            running: Vec::new(),
            next: 0,
            inline: false,
        }
    }

    /// Jobs run at once on the calling thread (deterministic sessions for tests and benchmarks).
    pub fn inline() -> Jobs {
        Jobs {
            inline: true,
            ..Jobs::threaded()
        }
    }

    /// True when jobs run on the calling thread.
    pub fn is_inline(&self) -> bool {
        self.inline
    }

    /// The running jobs, oldest first.
    pub fn running(&self) -> &[Running] {
        &self.running
    }

    /// Starts `work`.
    pub fn spawn(&mut self, work: Work) {
        let id = self.next;
        self.next += 1;
        let cancel = Cancel::new();
        let task = work.task.clone();
        self.running.push(Running {
            id,
            task: task.clone(),
            progress: Progress {
                done: 0,
                total: 0,
                message: "starting".into(),
            },
            started: Instant::now(),
            cancel: cancel.clone(),
        });
        let tx = self.tx.clone();
        let ptx = self.tx.clone();
        let job = Job::new(cancel, move |p| {
            // A closed channel means the workstation is gone; the work then just finishes.
            let _ = ptx.send(Msg::Progress(id, p.clone()));
        });
        let run = move || {
            let r = work.run(&job);
            let _ = tx.send(Msg::Done(id, Command::Finish(task, r)));
        };
        if self.inline {
            run();
        } else {
            std::thread::Builder::new()
                .name(format!("populace-job-{id}"))
                .spawn(run)
                .map(drop)
                .unwrap_or_else(|e| {
                    let _ = self.tx.send(Msg::Done(
                        id,
                        Command::Finish(
                            self.running
                                .last()
                                .map(|r| r.task.clone())
                                .unwrap_or(Task::Save),
                            Err(crate::Error::invalid(
                                "job",
                                format!("cannot start a thread: {e}"),
                                "close other programs and try again",
                            )),
                        ),
                    ));
                });
        }
    }

    /// Commands for the session from the jobs since the last call: progress, then outcomes.
    pub fn drain(&mut self) -> Vec<Command> {
        let mut out = Vec::new();
        while let Ok(m) = self.rx.try_recv() {
            match m {
                Msg::Progress(id, p) => {
                    if let Some(r) = self.running.iter_mut().find(|r| r.id == id) {
                        r.progress = p.clone();
                        out.push(Command::Progress(r.task.clone(), p));
                    }
                }
                Msg::Done(id, c) => {
                    self.running.retain(|r| r.id != id);
                    out.push(c);
                }
            }
        }
        out
    }

    /// Asks every running job to stop; returns how many were asked.
    pub fn cancel_all(&mut self) -> usize {
        for r in &self.running {
            r.cancel.cancel();
        }
        self.running.len()
    }

    /// True while a job of this kind runs (one analysis at a time, one GA at a time).
    pub fn is_running(&self, task: &Task) -> bool {
        self.running
            .iter()
            .any(|r| std::mem::discriminant(&r.task) == std::mem::discriminant(task))
    }

    /// Waits until every job finished (tests), giving up after `timeout`.
    pub fn wait(&mut self, timeout: Duration) -> Vec<Command> {
        let t0 = Instant::now();
        let mut out = self.drain();
        while !self.running.is_empty() && t0.elapsed() < timeout {
            std::thread::sleep(Duration::from_millis(10));
            out.extend(self.drain());
        }
        out
    }
}
