//! The watchdog: a thread, independent of the control loop, that damps the motors when the
//! loop has not ticked for `deploy.safety.watchdog_ms`.

use super::clock::Clock;
use super::robot::{CommandSink, MotorCommand};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::thread::JoinHandle;
use std::time::Duration;

/// The control loop's side of the watchdog.
pub struct Watchdog {
    heartbeat_ns: Arc<AtomicU64>,
    fired: Arc<AtomicBool>,
    quit: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Watchdog {
    /// Starts the watchdog thread: when `clock` has moved `limit` past the last heartbeat, it
    /// sends `damping` through `sink` (repeatedly, every poll, until the loop beats again or
    /// the watchdog is dropped) and marks itself fired.
    pub fn start(
        clock: Arc<dyn Clock>,
        sink: Arc<dyn CommandSink>,
        damping: MotorCommand,
        limit: Duration,
    ) -> anyhow::Result<Self> {
        let heartbeat_ns = Arc::new(AtomicU64::new(clock.now().as_nanos() as u64));
        let fired = Arc::new(AtomicBool::new(false));
        let quit = Arc::new(AtomicBool::new(false));
        let (hb, f, q) = (heartbeat_ns.clone(), fired.clone(), quit.clone());
        let poll = (limit / 10).max(Duration::from_millis(1));
        let thread = std::thread::Builder::new()
            .name("physhsi-watchdog".into())
            .spawn(move || {
                while !q.load(Ordering::Acquire) {
                    let since = clock.now().saturating_sub(Duration::from_nanos(hb.load(Ordering::Acquire)));
                    if since > limit {
                        if !f.swap(true, Ordering::AcqRel) {
                            tracing::error!(
                                since_ms = since.as_secs_f32() * 1e3,
                                "watchdog: control loop stalled, damping"
                            );
                        }
                        if let Err(e) = sink.send(&damping) {
                            tracing::error!("watchdog: sending damping failed: {e}");
                        }
                    }
                    std::thread::sleep(poll);
                }
            })
            .map_err(|e| anyhow::anyhow!("starting the watchdog thread: {e}"))?;
        Ok(Self { heartbeat_ns, fired, quit, thread: Some(thread) })
    }

    /// The loop is alive at `now`.
    pub fn beat(&self, now: Duration) {
        self.heartbeat_ns.store(now.as_nanos() as u64, Ordering::Release);
    }

    /// Whether the watchdog has damped the motors.
    pub fn fired(&self) -> bool {
        self.fired.load(Ordering::Acquire)
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.quit.store(true, Ordering::Release);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
