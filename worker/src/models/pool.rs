//! Loaded models that callers borrow one each, so that threads run their
//! own sessions at once: a session is one-threaded (see `open_session`), and
//! one shared behind a lock makes every other caller wait on its runs.

use std::sync::{Mutex, OnceLock};

/// Models of one kind, loaded on demand: as many as callers held at once.
pub struct Pool<T> {
    load: fn() -> Option<T>,
    idle: Mutex<Vec<T>>,
    /// Whether the first load worked; a model that is not installed is not
    /// tried again on every call.
    installed: OnceLock<bool>,
}

impl<T> Pool<T> {
    pub const fn new(load: fn() -> Option<T>) -> Pool<T> {
        Pool { load, idle: Mutex::new(Vec::new()), installed: OnceLock::new() }
    }

    /// Runs `f` on an idle model, or on one more loaded when all are in use;
    /// None when the model does not load.
    ///
    /// ```
    /// use mst::models::Pool;
    /// static SQUARES: Pool<Vec<u32>> = Pool::new(|| Some((0..10).map(|i| i * i).collect()));
    /// assert_eq!(SQUARES.with(|s| s.get(3).copied()), Some(9));
    /// static MISSING: Pool<u32> = Pool::new(|| None);
    /// assert_eq!(MISSING.with(|x| Some(*x)), None);
    /// ```
    pub fn with<R>(&self, f: impl FnOnce(&mut T) -> Option<R>) -> Option<R> {
        let installed = self.installed.get_or_init(|| match (self.load)() {
            Some(first) => {
                self.put(first);
                true
            }
            None => false,
        });
        if !installed {
            return None;
        }
        let idle = self.idle.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let mut model = idle.or_else(self.load)?;
        let out = f(&mut model);
        self.put(model);
        out
    }

    fn put(&self, model: T) {
        self.idle.lock().unwrap_or_else(|e| e.into_inner()).push(model);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Barrier;
    use std::sync::atomic::{AtomicU32, Ordering};

    static LOADED: AtomicU32 = AtomicU32::new(0);
    static NUMBERED: Pool<u32> = Pool::new(|| Some(LOADED.fetch_add(1, Ordering::SeqCst)));

    /// Two callers at once hold a model each (one shared model would make the
    /// second wait for the first, and this test would hang at the barrier);
    /// afterwards the two are idle and reused, not loaded again.
    #[test]
    fn callers_at_once_hold_their_own() {
        let both = Barrier::new(2);
        let held = || {
            NUMBERED.with(|n| {
                both.wait();
                Some(*n)
            })
        };
        let (a, b) = std::thread::scope(|s| {
            let one = s.spawn(held);
            let two = s.spawn(held);
            (one.join().unwrap(), two.join().unwrap())
        });
        assert!(a.is_some() && b.is_some() && a != b, "{a:?} and {b:?}");
        assert_eq!(LOADED.load(Ordering::SeqCst), 2);
        for _ in 0..3 {
            NUMBERED.with(|n| Some(*n)).unwrap();
        }
        assert_eq!(LOADED.load(Ordering::SeqCst), 2, "idle models are reused");
    }
}
