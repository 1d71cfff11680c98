//! systemd's service protocol, for `nurse.service` (`Type=notify`, `docs/install.md`): `READY=1`
//! once the server listens, `STOPPING=1` when a stop signal ends it, and `WATCHDOG=1` from the
//! loop that watches the run under way ([`super::runs::Runs::watch_dead_man`]), only while that
//! run keeps cycling. A run whose loop has not cycled for [`RUN_HUNG`], or a server whose
//! runtime no longer turns that loop, stops the pings: systemd then ends the process at its
//! `WatchdogSec` and starts it again, and the boards, which no longer hear the host, stop on
//! their own and hold (`RELIABILITY.md`); the new process moves nothing before it is sure of
//! the arm's zero (`docs/cli.md`, "Homing the robot").
//!
//! Without `NOTIFY_SOCKET` (not started by systemd) every call here does nothing.

use std::time::{Duration, Instant};

use sd_notify::NotifyState;

/// A run whose loop has not sent a cycle for this long is hung: 100 of its 20 ms cycles.
pub const RUN_HUNG: Duration = Duration::from_secs(2);

/// Pings this many times per watchdog interval, so that one late tick is not a restart.
const PINGS_PER_INTERVAL: u32 = 4;

/// Tells systemd that the server listens.
pub fn ready() {
    // Nothing to do about a service manager that cannot be told: it ends the unit itself.
    let _ = sd_notify::notify(&[NotifyState::Ready]);
}

/// Tells systemd that the server is stopping (a signal; the run under way stops smoothly).
pub fn stopping() {
    let _ = sd_notify::notify(&[NotifyState::Stopping]);
}

/// The watchdog's pings, at most four per interval systemd asked for.
#[derive(Debug)]
pub struct Watchdog {
    /// `WATCHDOG_USEC`, when systemd watches this process.
    interval: Option<Duration>,
    last_ping: Option<Instant>,
    /// Whether the last beat found the run hung (said once, not at every tick).
    hung: bool,
}

impl Watchdog {
    /// The watchdog systemd set up for this process (`WATCHDOG_USEC`, `WATCHDOG_PID`), if any.
    #[must_use]
    pub fn from_env() -> Self {
        Self {
            interval: sd_notify::watchdog_enabled(),
            last_ping: None,
            hung: false,
        }
    }

    /// One turn of the watching loop: pings when `since_last_cycle` (how long the run under way
    /// has not cycled; `None` without a run) is under [`RUN_HUNG`] and a ping is due.
    pub fn beat(&mut self, since_last_cycle: Option<Duration>) {
        let Some(interval) = self.interval else {
            return;
        };
        if let Some(silent) = since_last_cycle.filter(|s| *s >= RUN_HUNG) {
            if !self.hung {
                eprintln!(
                    "nurse-ctl ui: the run has not cycled for {:.1} s: no more watchdog pings \
                     (systemd restarts the service {:.0} s after the last one)",
                    silent.as_secs_f64(),
                    interval.as_secs_f64()
                );
            }
            self.hung = true;
            return;
        }
        self.hung = false;
        let due = interval / PINGS_PER_INTERVAL;
        if self.last_ping.is_none_or(|at| at.elapsed() >= due) {
            let _ = sd_notify::notify(&[NotifyState::Watchdog]);
            self.last_ping = Some(Instant::now());
        }
    }

    /// Whether systemd watches this process.
    #[must_use]
    pub const fn enabled(&self) -> bool {
        self.interval.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn watching(interval: Duration) -> Watchdog {
        Watchdog {
            interval: Some(interval),
            last_ping: None,
            hung: false,
        }
    }

    #[test]
    fn a_cycling_run_is_pinged_for_and_a_hung_one_is_not() {
        let mut dog = watching(Duration::from_secs(8));
        dog.beat(Some(Duration::from_millis(20)));
        let first = dog.last_ping.expect("a ping for a cycling run");
        // Not due again within a quarter of the interval.
        dog.beat(None);
        assert_eq!(dog.last_ping, Some(first));
        dog.last_ping = Some(first - Duration::from_secs(2));
        dog.beat(Some(RUN_HUNG));
        assert!(dog.hung);
        assert_eq!(
            dog.last_ping,
            Some(first - Duration::from_secs(2)),
            "no ping when hung"
        );
        dog.beat(Some(RUN_HUNG - Duration::from_millis(1)));
        assert!(!dog.hung);
        assert!(
            dog.last_ping.unwrap() >= first,
            "pinged again once it cycles"
        );
    }

    #[test]
    fn without_systemd_nothing_is_sent() {
        let mut dog = Watchdog {
            interval: None,
            last_ping: None,
            hung: false,
        };
        dog.beat(None);
        assert!(dog.last_ping.is_none());
        assert!(!dog.enabled());
    }
}
