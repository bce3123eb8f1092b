//! One shutdown for every task (mini-redis's shape): the daemon holds the sender, each task
//! a [`Shutdown`] whose `wait` resolves once stop is signalled; no global flag.

use tokio::sync::watch;

/// A task's view of the shutdown signal.
#[derive(Debug, Clone)]
pub struct Shutdown {
    rx: watch::Receiver<bool>,
}

/// The daemon's end: `trigger` stops every [`Shutdown`] cloned from it.
#[derive(Debug)]
pub struct Trigger {
    tx: watch::Sender<bool>,
}

/// A connected trigger and listener.
pub fn channel() -> (Trigger, Shutdown) {
    let (tx, rx) = watch::channel(false);
    (Trigger { tx }, Shutdown { rx })
}

impl Trigger {
    /// Signal shutdown to every listener.
    pub fn trigger(&self) {
        self.tx.send_replace(true);
    }

    /// Another listener.
    pub fn listener(&self) -> Shutdown {
        Shutdown {
            rx: self.tx.subscribe(),
        }
    }
}

impl Shutdown {
    /// Resolves once shutdown is signalled (at once if it already was, or if the trigger is
    /// gone).
    pub async fn wait(&mut self) {
        let _ = self.rx.wait_for(|stop| *stop).await;
    }

    #[cfg(test)]
    fn is_triggered(&self) -> bool {
        *self.rx.borrow()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test]
    async fn every_listener_wakes_once_triggered() {
        let (t, s) = channel();
        let mut a = s.clone();
        let mut b = t.listener();
        assert!(!a.is_triggered());
        let h = tokio::spawn(async move {
            a.wait().await;
            1
        });
        t.trigger();
        assert_eq!(h.await.unwrap(), 1);
        b.wait().await;
        // Waiting again after the signal returns at once.
        b.wait().await;
        assert!(b.is_triggered());
    }
}
