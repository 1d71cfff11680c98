//! The server's connections, bounded before anyone is known to be the owner, so that no one
//! who merely reaches the port can starve the emergency stop or the owner's pages.
//!
//! - Every request's headers must arrive within [`HEADER_READ_TIMEOUT`] of the connection
//!   waiting for them (a fresh connection or an idle keep-alive one), else it is closed
//!   (hyper's `header_read_timeout`, which needs a timer: `axum::serve` sets none).
//! - At most [`MAX_UNPROVEN`] connections that have not yet made a request with the owner's
//!   credentials are held: a new one closes the oldest of them. A connection that has (the
//!   access guard marks it through [`Owner`]) is never closed for another, so idle
//!   connections by the thousand cost a page nothing, and a new connection (a `POST
//!   /api/stop`) always gets in and is answered.
//! - Past that, the page's own live channel carries the stop too (`docs/ui.md`), which needs
//!   no new connection at all.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use tokio::net::TcpListener;
use tokio::sync::Notify;

/// How long a connection may take to send a request's headers.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(5);

/// Connections held that have not yet shown the owner's credentials.
pub const MAX_UNPROVEN: usize = 64;

/// One connection, as the access guard and the cap see it.
#[derive(Debug, Default)]
struct Conn {
    proven: AtomicBool,
    closed_for_another: Notify,
}

/// The connections not yet proven, oldest first.
#[derive(Debug, Default)]
struct Unproven(Mutex<VecDeque<Arc<Conn>>>);

impl Unproven {
    fn list(&self) -> std::sync::MutexGuard<'_, VecDeque<Arc<Conn>>> {
        self.0.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Takes in `conn`, closing the oldest unproven connection if the cap is reached.
    fn admit(&self, conn: &Arc<Conn>) {
        let mut list = self.list();
        while list.len() >= MAX_UNPROVEN {
            if let Some(oldest) = list.pop_front() {
                oldest.closed_for_another.notify_one();
            }
        }
        list.push_back(Arc::clone(conn));
    }

    fn forget(&self, conn: &Arc<Conn>) {
        self.list().retain(|c| !Arc::ptr_eq(c, conn));
    }
}

/// The handle every request of a connection carries (a request extension): the access guard
/// calls [`Owner::proven`] when the request had the owner's credentials.
#[derive(Debug, Clone)]
pub struct Owner {
    conn: Arc<Conn>,
    unproven: Arc<Unproven>,
}

impl Owner {
    /// The connection is its owner's: the cap never closes it.
    pub fn proven(&self) {
        if !self.conn.proven.swap(true, Ordering::SeqCst) {
            self.unproven.forget(&self.conn);
        }
    }
}

/// Serves `app` on `listener` until `shutdown` resolves.
pub async fn serve(listener: TcpListener, app: Router, shutdown: impl Future<Output = ()>) {
    let unproven = Arc::new(Unproven::default());
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        let (stream, _) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(a) => a,
                // Out of file descriptors and the like: wait a moment rather than spin.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(10)).await;
                    continue;
                }
            },
            () = &mut shutdown => return,
        };
        let conn = Arc::new(Conn::default());
        unproven.admit(&conn);
        let owner = Owner {
            conn: Arc::clone(&conn),
            unproven: Arc::clone(&unproven),
        };
        let app = app.clone();
        let unproven = Arc::clone(&unproven);
        tokio::spawn(async move {
            let service =
                hyper::service::service_fn(move |mut request: hyper::Request<Incoming>| {
                    request.extensions_mut().insert(owner.clone());
                    let mut app = app.clone();
                    tower_service::Service::call(&mut app, request)
                });
            let mut builder = hyper::server::conn::http1::Builder::new();
            builder
                .timer(TokioTimer::new())
                .header_read_timeout(HEADER_READ_TIMEOUT);
            let connection = builder
                .serve_connection(TokioIo::new(stream), service)
                .with_upgrades();
            tokio::select! {
                _ = connection => {}
                () = conn.closed_for_another.notified() => {}
            }
            unproven.forget(&conn);
        });
    }
}
