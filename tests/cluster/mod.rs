//! A throwaway PostgreSQL cluster for the tests of one test binary, under `target/tmp/`.
//!
//! - The server is Debian's (`scripts/test` installs the `postgresql` package where it is
//!   missing): `initdb` and `pg_ctl` are taken from the newest `/usr/lib/postgresql/<version>/bin`
//!   found at run time, or from `NURSE_PG_BIN`. A binary that finds none fails, saying so: these
//!   tests are never skipped.
//! - PostgreSQL refuses to run as root: when the tests are root, the cluster's folder is given to
//!   the unprivileged `postgres` user and every server program runs as it.
//! - Its folder is `target/tmp/pg-<test binary>`, or, where the `postgres` user cannot pass a
//!   folder above it (a checkout under a private home), one of the system's temporary folder.
//! - It listens on a unix socket in its own folder and, for the TLS tests, on the loopback
//!   address only, where it takes TLS connections only (`hostnossl ... reject`) with a
//!   self-signed certificate for `localhost` made by `openssl` ([`Cluster::ca_file`]). Every
//!   login needs a password (SCRAM), so that the tests of a wrong password mean something.
//! - One cluster is shared by the tests running at a time: each test holds an `Arc` of it, and
//!   the last to let go (at its end, also when it fails) stops the server. A later test starts
//!   it again on the same files. A server left behind by a test binary that was killed is
//!   stopped and its files removed before the next binary initialises its own.
//!
//! Each test makes a database of its own ([`Cluster::new_database`]), owned by the cluster's
//! clinic administrator [`ADMIN`], a role with CREATEROLE and no superuser rights: the role
//! `nurse-ctl clinic init` is meant to run as.

#![allow(dead_code)] // each test file uses its own part of this

use std::os::unix::fs::{MetadataExt as _, PermissionsExt as _};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, Mutex, OnceLock, Weak};

/// The cluster's superuser, used only to make the administrator and the test databases.
pub(crate) const SUPERUSER: &str = "postgres";
/// A password for a cluster reachable only through a socket under `target/`.
const SUPERUSER_PASSWORD: &str = "superuser-test";
/// The clinic's administrator: owns the test databases, may create roles, is no superuser.
pub(crate) const ADMIN: &str = "nurse_admin";
/// The administrator's password.
pub(crate) const ADMIN_PASSWORD: &str = "admin-test";
/// The loopback port (it also names the socket file, `.s.PGSQL.<port>`): one found free when
/// the binary first starts its cluster, kept across restarts.
static PORT: OnceLock<u16> = OnceLock::new();
/// A unix socket's path must fit in `sun_path` (108 bytes with its terminating NUL).
const MAX_SOCKET_PATH: usize = 107;

/// The running cluster.
pub(crate) struct Cluster {
    root: PathBuf,
    port: u16,
    socket_dir: PathBuf,
    bin: PathBuf,
    run_as: Option<(u32, u32)>,
}

static SHARED: Mutex<Weak<Cluster>> = Mutex::new(Weak::new());
/// The server's `max_connections`, [`DEFAULT_MAX_CONNECTIONS`] unless a binary (the sync
/// benchmark's 200 devices) sets more with [`set_max_connections`] before its first cluster.
static MAX_CONNECTIONS: OnceLock<u32> = OnceLock::new();
const DEFAULT_MAX_CONNECTIONS: u32 = 60;

/// Sets the cluster's `max_connections`; only before this binary's first [`shared`].
pub(crate) fn set_max_connections(n: u32) {
    let _ = MAX_CONNECTIONS.set(n);
}
/// Set once this process has initialised its cluster's files (a restart reuses them).
static INITIALISED: OnceLock<()> = OnceLock::new();

/// The cluster of this test binary, started if no test holds it.
///
/// # Panics
/// When PostgreSQL cannot be found or started, with the reason.
pub(crate) fn shared() -> Arc<Cluster> {
    let mut slot = SHARED
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(cluster) = slot.upgrade() {
        return cluster;
    }
    let cluster = Arc::new(Cluster::start());
    *slot = Arc::downgrade(&cluster);
    cluster
}

impl Cluster {
    fn start() -> Self {
        let bin = find_bin();
        let name = std::env::current_exe()
            .ok()
            .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .and_then(|s| s.split('-').next().map(str::to_owned))
            .unwrap_or_else(|| "tests".to_owned());
        let run_as = unprivileged_user();
        let root = cluster_root(&name, run_as);
        let socket_dir = root.join("socket");
        let port = *PORT.get_or_init(free_port);
        let socket = socket_path(&root, port);
        assert!(
            socket.as_os_str().len() <= MAX_SOCKET_PATH,
            "the PostgreSQL socket {} is longer than the {MAX_SOCKET_PATH} bytes a unix socket \
             path may have: build in a shorter folder (CARGO_TARGET_DIR)",
            socket.display()
        );
        let cluster = Self {
            root,
            port,
            socket_dir,
            bin,
            run_as,
        };
        if INITIALISED.get().is_none() {
            cluster.initialise();
            let _ = INITIALISED.set(());
        }
        cluster.pg_ctl(&["start", "-w", "-t", "120", "-l"], Some(&cluster.log()));
        cluster.bootstrap();
        cluster
    }

    fn data(&self) -> PathBuf {
        self.root.join("data")
    }

    fn log(&self) -> PathBuf {
        self.root.join("server.log")
    }

    /// Removes what an earlier binary left (stopping its server) and runs `initdb`.
    fn initialise(&self) {
        if self.data().join("postmaster.pid").exists() {
            // A server of a binary that was killed before its cluster could stop.
            let _ = self
                .command("pg_ctl")
                .args(["stop", "-m", "immediate", "-D"])
                .arg(self.data())
                .output();
        }
        if self.root.exists() {
            std::fs::remove_dir_all(&self.root)
                .unwrap_or_else(|e| panic!("cannot remove {}: {e}", self.root.display()));
        }
        std::fs::create_dir_all(&self.socket_dir).unwrap();
        let password_file = self.root.join("superuser-password");
        std::fs::write(&password_file, SUPERUSER_PASSWORD).unwrap();
        for path in [&self.root, &self.socket_dir, &password_file] {
            if let Some((uid, gid)) = self.run_as {
                std::os::unix::fs::chown(path, Some(uid), Some(gid)).unwrap();
            }
        }
        std::fs::set_permissions(&self.root, std::fs::Permissions::from_mode(0o700)).unwrap();
        if let Some(closed) = self
            .run_as
            .and_then(|(uid, _)| unreachable_ancestor(&self.root, uid))
        {
            panic!(
                "{} does not let other users through: the PostgreSQL server runs as the user \
                 'postgres' and must reach {}; chmod o+x it",
                closed.display(),
                self.root.display()
            );
        }
        let out = self
            .command("initdb")
            .arg("-D")
            .arg(self.data())
            .args([
                "-U",
                SUPERUSER,
                "-A",
                "scram-sha-256",
                "-E",
                "UTF8",
                "--no-locale",
            ])
            .args(["--no-sync", "--no-instructions"])
            .arg(format!("--pwfile={}", password_file.display()))
            .output()
            .expect("initdb runs");
        must_succeed("initdb", &out);
        self.make_certificate();
        let settings = format!(
            "\n# The clinic tests: a unix socket of their own, TLS on loopback, speed over \
             durability.\n\
             listen_addresses = '127.0.0.1'\nunix_socket_directories = '{}'\nport = {}\n\
             ssl = on\nssl_cert_file = 'server.crt'\nssl_key_file = 'server.key'\n\
             max_connections = {}\nfsync = off\nsynchronous_commit = off\nfull_page_writes = off\n",
            self.socket_dir.display(),
            self.port,
            MAX_CONNECTIONS
                .get()
                .copied()
                .unwrap_or(DEFAULT_MAX_CONNECTIONS)
        );
        // TCP without TLS is turned away before initdb's password lines are looked at.
        let hba = self.data().join("pg_hba.conf");
        let lines = std::fs::read_to_string(&hba).unwrap();
        std::fs::write(&hba, format!("hostnossl all all all reject\n{lines}")).unwrap();
        let conf = self.data().join("postgresql.conf");
        let mut text = std::fs::read_to_string(&conf).unwrap();
        text.push_str(&settings);
        std::fs::write(&conf, text).unwrap();
    }

    /// A self-signed certificate for `localhost`, the server's (in its data folder, the key
    /// readable by the server's user only) and a copy the clients may trust ([`Self::ca_file`]).
    /// It is an end entity's (`CA:FALSE`), as a server's must be for rustls: openssl's default
    /// `CA:TRUE` is refused as "CA used as end entity".
    fn make_certificate(&self) {
        let (crt, key) = (
            self.data().join("server.crt"),
            self.data().join("server.key"),
        );
        let out = Command::new("openssl")
            .args([
                "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
            ])
            .args([
                "-subj",
                "/CN=localhost",
                "-addext",
                "subjectAltName=DNS:localhost",
                "-addext",
                "basicConstraints=critical,CA:FALSE",
            ])
            .arg("-keyout")
            .arg(&key)
            .arg("-out")
            .arg(&crt)
            .output()
            .expect("openssl runs (Debian's openssl package)");
        must_succeed("openssl req", &out);
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
        for path in [&crt, &key] {
            if let Some((uid, gid)) = self.run_as {
                std::os::unix::fs::chown(path, Some(uid), Some(gid)).unwrap();
            }
        }
        std::fs::copy(&crt, self.ca_file()).unwrap();
    }

    /// The server's certificate, for a client's trust store (`SSL_CERT_FILE`).
    pub(crate) fn ca_file(&self) -> PathBuf {
        self.root.join("ca.crt")
    }

    /// A connection URL over loopback TCP to `localhost`, with `sslmode`.
    pub(crate) fn tcp_url(
        &self,
        user: &str,
        password: &str,
        database: &str,
        sslmode: &str,
    ) -> String {
        format!(
            "postgresql://{user}:{password}@localhost:{}/{database}?sslmode={sslmode}",
            self.port
        )
    }

    /// The administrator role (once per cluster).
    fn bootstrap(&self) {
        let mut su = self.connect(SUPERUSER, SUPERUSER_PASSWORD, "postgres");
        su.batch_execute(&format!(
            "DO $$ BEGIN
                 CREATE ROLE {ADMIN} LOGIN CREATEROLE PASSWORD '{ADMIN_PASSWORD}';
             EXCEPTION WHEN duplicate_object THEN NULL;
             END $$;"
        ))
        .expect("the administrator role");
    }

    /// A program of the server's bin folder, run as the cluster's owner.
    fn command(&self, program: &str) -> Command {
        let mut command = Command::new(self.bin.join(program));
        command.current_dir(&self.root).env("LC_ALL", "C");
        if let Some((uid, gid)) = self.run_as {
            command.uid(uid).gid(gid);
        }
        command
    }

    fn pg_ctl(&self, args: &[&str], log: Option<&Path>) {
        let mut command = self.command("pg_ctl");
        command.arg("-D").arg(self.data()).args(args);
        if let Some(log) = log {
            command.arg(log);
        }
        let out = command.output().expect("pg_ctl runs");
        if !out.status.success() {
            let log = std::fs::read_to_string(self.log()).unwrap_or_default();
            panic!(
                "pg_ctl {args:?} failed: {}{}\nserver log:\n{log}",
                String::from_utf8_lossy(&out.stdout),
                String::from_utf8_lossy(&out.stderr)
            );
        }
    }

    /// Kills the server as a crash would (`pg_ctl stop -m immediate`): every connection is
    /// cut, nothing is shut down cleanly. [`Self::restart`] brings it back on the same files.
    pub(crate) fn kill_server(&self) {
        self.pg_ctl(&["stop", "-m", "immediate", "-w", "-t", "60"], None);
    }

    /// Starts the server again after [`Self::kill_server`] (it recovers from its WAL).
    pub(crate) fn restart(&self) {
        self.pg_ctl(&["start", "-w", "-t", "120", "-l"], Some(&self.log()));
    }

    /// A connection URL over the cluster's socket.
    pub(crate) fn url(&self, user: &str, password: &str, database: &str) -> String {
        format!(
            "postgresql://{user}:{password}@/{database}?host={}&port={}",
            self.socket_dir.display(),
            self.port
        )
    }

    /// A client logged in as `user`.
    ///
    /// # Panics
    /// If the login fails.
    pub(crate) fn connect(&self, user: &str, password: &str, database: &str) -> postgres::Client {
        self.try_connect(user, password, database)
            .unwrap_or_else(|e| panic!("{user} logs in to {database}: {e}"))
    }

    /// A login as `user`, which may fail.
    pub(crate) fn try_connect(
        &self,
        user: &str,
        password: &str,
        database: &str,
    ) -> Result<postgres::Client, postgres::Error> {
        self.url(user, password, database)
            .parse::<postgres::Config>()
            .expect("a well-formed URL")
            .connect(postgres::NoTls)
    }

    /// A new, empty database owned by [`ADMIN`] (dropped first if an earlier run left it).
    pub(crate) fn new_database(&self, name: &str) -> String {
        let mut su = self.connect(SUPERUSER, SUPERUSER_PASSWORD, "postgres");
        // Each its own statement: neither may run inside a transaction block.
        su.batch_execute(&format!("DROP DATABASE IF EXISTS {name} WITH (FORCE)"))
            .expect("the test database dropped");
        su.batch_execute(&format!("CREATE DATABASE {name} OWNER {ADMIN}"))
            .expect("a test database");
        name.to_owned()
    }

    /// The administrator's URL of `database`.
    pub(crate) fn admin_url(&self, database: &str) -> String {
        self.url(ADMIN, ADMIN_PASSWORD, database)
    }

    /// A client logged in as the administrator.
    pub(crate) fn admin(&self, database: &str) -> postgres::Client {
        self.connect(ADMIN, ADMIN_PASSWORD, database)
    }

    /// A client logged in as the cluster's superuser: for what the administrator may not set
    /// (a role's `log_statement`, to see what a client sends).
    pub(crate) fn superuser(&self, database: &str) -> postgres::Client {
        self.connect(SUPERUSER, SUPERUSER_PASSWORD, database)
    }

    /// The server's log so far.
    pub(crate) fn server_log(&self) -> String {
        std::fs::read_to_string(self.log()).unwrap_or_default()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Under the slot's lock, so that a test asking for the cluster while the last holder's
        // server is still stopping waits for the stop, instead of starting a second server on
        // the same files and port ("another server might be running").
        let _slot = SHARED
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let out = self
            .command("pg_ctl")
            .arg("-D")
            .arg(self.data())
            .args(["stop", "-m", "fast", "-w", "-t", "60"])
            .output();
        match out {
            Ok(out) if out.status.success() => {}
            Ok(out) => eprintln!(
                "pg_ctl stop failed: {}",
                String::from_utf8_lossy(&out.stderr)
            ),
            Err(e) => eprintln!("pg_ctl stop did not run: {e}"),
        }
    }
}

/// `NURSE_PG_BIN`, else the newest of Debian's `/usr/lib/postgresql/<version>/bin`.
fn find_bin() -> PathBuf {
    if let Some(dir) = std::env::var_os("NURSE_PG_BIN") {
        let dir = PathBuf::from(dir);
        assert!(
            dir.join("initdb").is_file() && dir.join("pg_ctl").is_file(),
            "NURSE_PG_BIN={} has no initdb and pg_ctl",
            dir.display()
        );
        return dir;
    }
    let mut found: Vec<(u32, PathBuf)> = std::fs::read_dir("/usr/lib/postgresql")
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|entry| {
            let version = entry.file_name().to_str()?.parse::<u32>().ok()?;
            let bin = entry.path().join("bin");
            (bin.join("initdb").is_file() && bin.join("pg_ctl").is_file()).then_some((version, bin))
        })
        .collect();
    found.sort();
    match found.pop() {
        Some((version, bin)) if version >= 15 => bin,
        Some((version, bin)) => panic!(
            "PostgreSQL {version} at {} is older than the 15 the clinic needs: install Debian's \
             postgresql 15 or later (scripts/test does)",
            bin.display()
        ),
        None => panic!(
            "PostgreSQL not found: no initdb and pg_ctl under /usr/lib/postgresql/<version>/bin. \
             scripts/test installs Debian's postgresql package \
             (apt-get install --no-install-recommends postgresql); elsewhere set NURSE_PG_BIN to \
             the folder holding initdb and pg_ctl. These tests are not skipped without it."
        ),
    }
}

/// As root, the `postgres` user (Debian's package makes it); otherwise the tests' own user.
fn unprivileged_user() -> Option<(u32, u32)> {
    if !nix::unistd::geteuid().is_root() {
        return None;
    }
    let user = nix::unistd::User::from_name("postgres")
        .expect("the user database can be read")
        .expect(
            "the tests run as root and PostgreSQL refuses to: they need the unprivileged user \
             'postgres' that Debian's postgresql package makes (scripts/test installs it)",
        );
    Some((user.uid.as_raw(), user.gid.as_raw()))
}

/// The socket of a cluster in `root` on `port`.
fn socket_path(root: &Path, port: u16) -> PathBuf {
    root.join("socket").join(format!(".s.PGSQL.{port}"))
}

/// A loopback port that nothing listens on now.
fn free_port() -> u16 {
    std::net::TcpListener::bind(("127.0.0.1", 0))
        .and_then(|listener| listener.local_addr())
        .expect("a free loopback port")
        .port()
}

/// `target/tmp/pg-<test binary>`, unless the server's user cannot reach it or its socket's
/// path would be too long: then a folder of the system's temporary folder named after this
/// target folder (so that two checkouts do not share it), and the tests say so.
fn cluster_root(name: &str, run_as: Option<(u32, u32)>) -> PathBuf {
    use std::hash::{Hash as _, Hasher as _};
    let target = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let preferred = target.join(format!("pg-{name}"));
    let closed = run_as.and_then(|(uid, _)| unreachable_ancestor(&preferred, uid));
    // The longest socket name: a five-digit port.
    let too_long = socket_path(&preferred, u16::MAX).as_os_str().len() > MAX_SOCKET_PATH;
    if closed.is_none() && !too_long {
        return preferred;
    }
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    target.hash(&mut hasher);
    let fallback = std::env::temp_dir().join(format!("nurse-pg-{name}-{:016x}", hasher.finish()));
    let reason = match closed {
        Some(dir) => format!("the user 'postgres' cannot pass {}", dir.display()),
        None => "the socket's path under target/ would be too long".to_owned(),
    };
    eprintln!(
        "the PostgreSQL test cluster is in {} instead of {}: {reason}",
        fallback.display(),
        preferred.display()
    );
    fallback
}

/// The first folder above `dir` that does not let the user `uid` through, if any (the server,
/// as another user, must reach its files and socket).
fn unreachable_ancestor(dir: &Path, uid: u32) -> Option<PathBuf> {
    dir.ancestors().skip(1).find_map(|ancestor| {
        let meta = std::fs::metadata(ancestor).ok()?;
        let passable = meta.mode() & 0o001 != 0 || meta.uid() == uid;
        (!passable).then(|| ancestor.to_path_buf())
    })
}

fn must_succeed(what: &str, out: &Output) {
    assert!(
        out.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}
