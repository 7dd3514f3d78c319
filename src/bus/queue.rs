//! A queue bounded in bytes, between a producer that must not wait long and a consumer
//! that may block (a Zenoh put under back-pressure).
//!
//! Owns: the hand-off of encoded messages from the engine thread to a publishing thread.
//! `push` blocks only while the queue holds more than its byte budget (a single message
//! larger than the budget is still accepted into an empty queue).

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex};

struct State<T> {
    items: VecDeque<(T, usize)>,
    bytes: usize,
    closed: bool,
}

/// The queue.
pub struct ByteQueue<T> {
    budget: usize,
    state: Mutex<State<T>>,
    changed: Condvar,
}

impl<T> ByteQueue<T> {
    /// An empty queue holding at most `budget` bytes.
    pub fn new(budget: usize) -> Self {
        let state = State {
            items: VecDeque::new(),
            bytes: 0,
            closed: false,
        };
        Self {
            budget,
            state: Mutex::new(state),
            changed: Condvar::new(),
        }
    }

    /// Appends `item` of `bytes` bytes, waiting while the queue is over budget.
    pub fn push(&self, item: T, bytes: usize) {
        let Ok(mut s) = self.state.lock() else { return };
        while !s.items.is_empty() && s.bytes + bytes > self.budget {
            let Ok(next) = self.changed.wait(s) else {
                return;
            };
            s = next;
        }
        s.bytes += bytes;
        s.items.push_back((item, bytes));
        self.changed.notify_all();
    }

    /// The oldest item; waits for one; `None` once closed and drained.
    pub fn pop(&self) -> Option<T> {
        let mut s = self.state.lock().ok()?;
        loop {
            if let Some((item, bytes)) = s.items.pop_front() {
                s.bytes -= bytes;
                self.changed.notify_all();
                return Some(item);
            }
            if s.closed {
                return None;
            }
            s = self.changed.wait(s).ok()?;
        }
    }

    /// No more pushes; `pop` drains what is left, then returns `None`.
    pub fn close(&self) {
        if let Ok(mut s) = self.state.lock() {
            s.closed = true;
            self.changed.notify_all();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn items_pass_in_order_and_the_budget_holds() {
        let q = Arc::new(ByteQueue::new(100));
        let c = q.clone();
        let consumer = std::thread::spawn(move || {
            let mut got = vec![];
            while let Some(x) = c.pop() {
                got.push(x);
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
            got
        });
        for k in 0..50u32 {
            q.push(k, 30);
            let bytes = q.state.lock().expect("lock").bytes;
            assert!(bytes <= 100, "{bytes} bytes queued");
        }
        q.push(99, 500); // larger than the budget: accepted once the queue is empty
        q.close();
        let got = consumer.join().expect("join");
        assert_eq!(got.len(), 51);
        assert!(got[..50].iter().copied().eq(0..50));
    }
}
