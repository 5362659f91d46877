//! Helpers that do a diagnosis's work away from the frame (its baseline's fit, its
//! candidates', its prediction-error fit): in the browser Web Workers, each with its own wasm
//! (`src/bin/pendulab_worker.rs`, built by Trunk beside the app and started by its loader
//! shim), natively threads. Jobs and outcomes are [`DiagnosisJob`]s and
//! [`DiagnosisOutcome`]s; in the browser they cross as bytes. A job a helper could not do (a
//! worker that does not load, a message it cannot read) comes back as [`Returned::FitHere`],
//! and the workspace does that work between frames as before, so a browser without workers
//! still diagnoses. Not egui.
//!
//! Why not a crate: the threads are a channel and `std::thread` (the identification's own
//! `map_on_threads` works the same way); the browser's side is `web_sys::Worker` and two
//! message handlers, which the wasm-bindgen book's worker examples use as well. Crates that
//! pool workers (`wasm_thread`, `gloo-worker`) add an async runtime or shared memory (which
//! needs cross-origin isolation headers that a static host may not send).

use crate::identify::diagnose::{DiagnosisJob, DiagnosisOutcome, JobId};

/// What the helpers call when work has come back that the next frame must take in (the
/// app asks for a frame): the frames need not follow each other at the display's rate while
/// the helpers work.
pub type Wake = std::sync::Arc<dyn Fn() + Send + Sync>;

/// What came back from the helpers.
#[derive(Debug)]
pub enum Returned {
    Done(Box<DiagnosisOutcome>),
    /// The work could not be done there: do it here.
    FitHere(JobId),
}

/// The helpers, and which diagnosis their work is for.
pub struct Helpers {
    /// Counts [`Helpers::forget`]s: jobs and outcomes of earlier ones are dropped.
    generation: u64,
    pool: Pool,
}

impl Helpers {
    /// As many helpers as the machine has cores, at most `most`; `None` where there are none
    /// (a browser without workers): the diagnosis is stepped between frames. In the browser
    /// they call `wake` when the diagnosis can go on (every job answered) or work came back
    /// to be done here; natively after every answer (a native frame is cheap).
    pub fn new(most: usize, wake: Option<Wake>) -> Option<Self> {
        let pool = Pool::start(most.max(1), wake)?;
        Some(Self {
            generation: 0,
            pool,
        })
    }

    /// How many helpers work (or are still starting).
    pub fn count(&self) -> usize {
        self.pool.count()
    }

    /// How many helpers have started and take jobs.
    pub fn ready(&self) -> usize {
        self.pool.ready()
    }

    /// Queues `jobs` for the helpers: each goes to the next helper free, as soon as one is
    /// (not at the next frame).
    pub fn submit(&mut self, jobs: Vec<DiagnosisJob>) {
        for job in jobs {
            self.pool.queue(self.generation, job);
        }
    }

    /// Drops the queued jobs, and the outcomes of those under way when they come back (the
    /// diagnosis they belonged to was stopped or replaced).
    pub fn forget(&mut self) {
        self.generation += 1;
        self.pool.forget(self.generation);
    }

    /// What has come back since the last poll.
    pub fn poll(&mut self) -> Vec<Returned> {
        self.pool
            .collect()
            .into_iter()
            .filter(|(generation, _)| *generation == self.generation)
            .map(|(_, back)| back)
            .collect()
    }
}

#[cfg(not(target_arch = "wasm32"))]
use native::Pool;
#[cfg(target_arch = "wasm32")]
use web::Pool;

#[cfg(not(target_arch = "wasm32"))]
mod native {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::mpsc::{channel, Receiver, Sender};
    use std::sync::{Arc, Mutex};

    use super::{DiagnosisJob, Returned, Wake};

    /// Threads that take jobs from one channel and answer on another; they end when the
    /// pool is dropped (after the job they are on).
    pub struct Pool {
        jobs: Sender<(u64, DiagnosisJob)>,
        back: Receiver<(u64, Returned)>,
        /// The generation whose jobs are run; the threads skip older ones.
        current: Arc<AtomicU64>,
        /// Jobs no thread could take (the threads are gone).
        refused: Vec<(u64, Returned)>,
        threads: usize,
    }

    impl Pool {
        /// Each thread calls `wake` after each answer it sends.
        pub fn start(most: usize, wake: Option<Wake>) -> Option<Self> {
            let threads = std::thread::available_parallelism()
                .map_or(1, |n| n.get())
                .min(most);
            let (jobs, queue) = channel::<(u64, DiagnosisJob)>();
            let (answer, back) = channel();
            let queue = Arc::new(Mutex::new(queue));
            let current = Arc::new(AtomicU64::new(0));
            for _ in 0..threads {
                let (queue, answer) = (Arc::clone(&queue), answer.clone());
                let current = Arc::clone(&current);
                let wake = wake.clone();
                std::thread::spawn(move || loop {
                    let next = queue.lock().ok().and_then(|q| q.recv().ok());
                    let Some((generation, job)) = next else {
                        return;
                    };
                    if generation != current.load(Ordering::Relaxed) {
                        continue;
                    }
                    let id = job.id();
                    let outcome = std::panic::catch_unwind(move || job.run());
                    let returned = match outcome {
                        Ok(outcome) => Returned::Done(Box::new(outcome)),
                        Err(_) => Returned::FitHere(id),
                    };
                    if answer.send((generation, returned)).is_err() {
                        return;
                    }
                    if let Some(wake) = &wake {
                        wake();
                    }
                });
            }
            Some(Self {
                jobs,
                back,
                current,
                refused: Vec::new(),
                threads,
            })
        }

        pub fn count(&self) -> usize {
            self.threads
        }

        pub fn ready(&self) -> usize {
            self.threads
        }

        /// Queues `job` on the threads' channel (the next thread free takes it).
        pub fn queue(&mut self, generation: u64, job: DiagnosisJob) {
            if let Err(refused) = self.jobs.send((generation, job)) {
                self.refused
                    .push((generation, Returned::FitHere(refused.0 .1.id())));
            }
        }

        /// The threads skip the queued jobs of generations before `generation`.
        pub fn forget(&mut self, generation: u64) {
            self.current.store(generation, Ordering::Relaxed);
        }

        pub fn collect(&mut self) -> Vec<(u64, Returned)> {
            let mut back: Vec<_> = self.refused.drain(..).collect();
            back.extend(self.back.try_iter());
            back
        }
    }
}

#[cfg(target_arch = "wasm32")]
mod web {
    use std::cell::RefCell;
    use std::collections::VecDeque;
    use std::rc::{Rc, Weak};

    use js_sys::Uint8Array;
    use wasm_bindgen::prelude::{Closure, JsValue};
    use wasm_bindgen::JsCast as _;
    use web_sys::{MessageEvent, Worker};

    use super::{DiagnosisJob, DiagnosisOutcome, JobId, Returned, Wake};

    /// The worker's loader, which Trunk writes beside the app (web/index.html).
    const WORKER_SCRIPT: &str = "./pendulab-worker_loader.js";
    /// A worker that has not said "ready" by then is given up, s.
    const START_TIMEOUT_SECS: f64 = 30.0;

    /// What a worker's handlers saw.
    enum Heard {
        Ready,
        Answer(Vec<u8>),
        /// A text answer (the worker could not read the job) or an error event.
        Failed,
    }

    enum State {
        Starting(web_time::Instant),
        Idle,
        Busy(u64, JobId),
        Broken,
    }

    struct Slot {
        worker: Worker,
        state: State,
    }

    /// The workers, the jobs waiting for one and what came back; the workers' handlers
    /// reach it between frames.
    struct Shared {
        slots: Vec<Slot>,
        queue: VecDeque<(u64, DiagnosisJob)>,
        back: Vec<(u64, Returned)>,
        wake: Option<Wake>,
    }

    impl Shared {
        /// Takes in what worker `index` said.
        fn hear(&mut self, index: usize, heard: Heard) {
            let Some(slot) = self.slots.get_mut(index) else {
                return;
            };
            let state = std::mem::replace(&mut slot.state, State::Idle);
            slot.state = match (heard, state) {
                (Heard::Ready, State::Starting(_)) => State::Idle,
                (Heard::Ready, state) => state,
                (Heard::Answer(bytes), State::Busy(generation, id)) => {
                    let returned = match DiagnosisOutcome::from_bytes(&bytes) {
                        Ok(outcome) => Returned::Done(Box::new(outcome)),
                        Err(_) => Returned::FitHere(id),
                    };
                    self.back.push((generation, returned));
                    State::Idle
                }
                (Heard::Failed, State::Busy(generation, id)) => {
                    self.back.push((generation, Returned::FitHere(id)));
                    State::Broken
                }
                // An answer to no job is stray.
                (Heard::Answer(_), state) => state,
                (Heard::Failed, _) => State::Broken,
            };
        }

        fn count(&self) -> usize {
            self.slots
                .iter()
                .filter(|s| !matches!(s.state, State::Broken))
                .count()
        }

        /// Posts the queued jobs to idle workers; once no worker is left, gives every job
        /// back to be done here.
        fn dispatch(&mut self) {
            if self.count() == 0 {
                let given_back = self
                    .queue
                    .drain(..)
                    .map(|(generation, job)| (generation, Returned::FitHere(job.id())));
                self.back.extend(given_back);
                return;
            }
            while let Some(slot) = self
                .slots
                .iter_mut()
                .find(|s| matches!(s.state, State::Idle))
            {
                let Some((generation, job)) = self.queue.pop_front() else {
                    return;
                };
                let id = job.id();
                let Ok(bytes) = job.to_bytes() else {
                    self.back.push((generation, Returned::FitHere(id)));
                    continue;
                };
                let message: JsValue = Uint8Array::from(bytes.as_slice()).into();
                if slot.worker.post_message(&message).is_err() {
                    slot.state = State::Broken;
                    self.back.push((generation, Returned::FitHere(id)));
                    continue;
                }
                slot.state = State::Busy(generation, id);
            }
        }
    }

    /// A worker's message and error handlers, kept while it lives.
    type Handlers = (
        Closure<dyn Fn(MessageEvent)>,
        Closure<dyn Fn(web_sys::Event)>,
    );

    /// The page's workers. A worker's answer is taken in, and the next job posted to it, in
    /// its message handler: the workers do not wait for the app's next frame.
    pub struct Pool {
        shared: Rc<RefCell<Shared>>,
        /// What the handlers heard while the shared state was in use (never, on the page's
        /// one thread; kept so that nothing is lost if it were).
        inbox: Rc<RefCell<Vec<(usize, Heard)>>>,
        _handlers: Vec<Handlers>,
    }

    impl Drop for Pool {
        fn drop(&mut self) {
            if let Ok(shared) = self.shared.try_borrow() {
                for slot in &shared.slots {
                    slot.worker.set_onmessage(None);
                    slot.worker.set_onerror(None);
                    slot.worker.terminate();
                }
            }
        }
    }

    /// Takes `heard` (and what waited in `inbox`) into `shared` and posts the next jobs.
    /// Returns what to call when the next frame must take in what came back: the helpers
    /// have nothing left to do (every job is answered, so the diagnosis can go on), or work
    /// came back to be done here.
    fn take_in(
        shared: &RefCell<Shared>,
        inbox: &RefCell<Vec<(usize, Heard)>>,
        heard: Option<(usize, Heard)>,
    ) -> Option<Wake> {
        let mut inbox = inbox.try_borrow_mut().ok()?;
        inbox.extend(heard);
        let mut shared = shared.try_borrow_mut().ok()?;
        for (index, heard) in inbox.drain(..) {
            shared.hear(index, heard);
        }
        shared.dispatch();
        let idle = shared.queue.is_empty()
            && !shared
                .slots
                .iter()
                .any(|s| matches!(s.state, State::Busy(..)));
        let given_back = shared
            .back
            .iter()
            .any(|(_, b)| matches!(b, Returned::FitHere(_)));
        let waits = !shared.back.is_empty() && (idle || given_back);
        shared.wake.clone().filter(|_| waits)
    }

    /// [`take_in`] from a worker's handler, and the app woken when it must take in.
    fn hear(
        shared: &Weak<RefCell<Shared>>,
        inbox: &Weak<RefCell<Vec<(usize, Heard)>>>,
        heard: (usize, Heard),
    ) {
        let (Some(shared), Some(inbox)) = (shared.upgrade(), inbox.upgrade()) else {
            return;
        };
        // Called once nothing is borrowed here.
        if let Some(wake) = take_in(&shared, &inbox, Some(heard)) {
            wake();
        }
    }

    impl Pool {
        pub fn start(most: usize, wake: Option<Wake>) -> Option<Self> {
            let cores = web_sys::window()
                .map(|w| w.navigator().hardware_concurrency())
                .filter(|n| n.is_finite() && *n >= 1.0)
                .map_or(1, |n| n as usize);
            let workers: Vec<Worker> = (0..cores.min(most))
                .filter_map(|_| Worker::new(WORKER_SCRIPT).ok())
                .collect();
            if workers.is_empty() {
                return None;
            }
            let shared = Rc::new(RefCell::new(Shared {
                slots: Vec::new(),
                queue: VecDeque::new(),
                back: Vec::new(),
                wake,
            }));
            let inbox = Rc::new(RefCell::new(Vec::new()));
            let mut handlers = Vec::new();
            let mut slots = Vec::new();
            for (index, worker) in workers.into_iter().enumerate() {
                let on_message = {
                    let (shared, inbox) = (Rc::downgrade(&shared), Rc::downgrade(&inbox));
                    Closure::<dyn Fn(MessageEvent)>::new(move |event: MessageEvent| {
                        let data = event.data();
                        let heard = if data.is_instance_of::<Uint8Array>() {
                            Heard::Answer(Uint8Array::new(&data).to_vec())
                        } else if data.as_string().as_deref() == Some("ready") {
                            Heard::Ready
                        } else {
                            Heard::Failed
                        };
                        hear(&shared, &inbox, (index, heard));
                    })
                };
                let on_error = {
                    let (shared, inbox) = (Rc::downgrade(&shared), Rc::downgrade(&inbox));
                    Closure::<dyn Fn(web_sys::Event)>::new(move |_| {
                        hear(&shared, &inbox, (index, Heard::Failed));
                    })
                };
                worker.set_onmessage(Some(on_message.as_ref().unchecked_ref()));
                worker.set_onerror(Some(on_error.as_ref().unchecked_ref()));
                handlers.push((on_message, on_error));
                slots.push(Slot {
                    worker,
                    state: State::Starting(web_time::Instant::now()),
                });
            }
            if let Ok(mut shared) = shared.try_borrow_mut() {
                shared.slots = slots;
            }
            Some(Self {
                shared,
                inbox,
                _handlers: handlers,
            })
        }

        pub fn count(&self) -> usize {
            self.shared.try_borrow().map_or(0, |s| s.count())
        }

        pub fn ready(&self) -> usize {
            self.shared.try_borrow().map_or(0, |s| {
                s.slots
                    .iter()
                    .filter(|s| matches!(s.state, State::Idle | State::Busy(..)))
                    .count()
            })
        }

        /// Queues `job`; an idle worker takes it at once.
        pub fn queue(&mut self, generation: u64, job: DiagnosisJob) {
            if let Ok(mut shared) = self.shared.try_borrow_mut() {
                shared.queue.push_back((generation, job));
            }
            take_in(&self.shared, &self.inbox, None);
        }

        /// Drops the queued jobs of generations before `generation`.
        pub fn forget(&mut self, generation: u64) {
            if let Ok(mut shared) = self.shared.try_borrow_mut() {
                shared.queue.retain(|(g, _)| *g >= generation);
            }
        }

        /// What the workers answered, with the generation of the job answered; gives up
        /// workers that did not start in time.
        pub fn collect(&mut self) -> Vec<(u64, Returned)> {
            if let Ok(mut shared) = self.shared.try_borrow_mut() {
                for slot in &mut shared.slots {
                    if let State::Starting(since) = slot.state {
                        if since.elapsed().as_secs_f64() > START_TIMEOUT_SECS {
                            slot.state = State::Broken;
                        }
                    }
                }
            }
            take_in(&self.shared, &self.inbox, None);
            self.shared
                .try_borrow_mut()
                .map(|mut s| s.back.drain(..).collect())
                .unwrap_or_default()
        }
    }
}
