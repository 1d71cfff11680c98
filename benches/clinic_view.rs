//! The clinic's dashboard (`nurse-ctl ui --clinic`, `GET /api/clinic/patients`) over 1,000
//! patients on 200 devices: the time of `clinic::view::dashboard` as a therapist's login under
//! row-level security, and the plans of its two queries.
//!
//! The database is a throwaway PostgreSQL cluster under `target/` (the tests' harness,
//! `tests/cluster`). The 200 devices are registered with `clinic::devices::add` (a role each);
//! their patients and history are then written in bulk by the administrator, as a year of
//! syncs would leave them: 5 patients per device, 26 weeks of 1 to 5 sessions a week each
//! (about 78,000 sessions, with the summary JSON a run gives, the hand's figures and, every
//! third, VARONE's: migration V5's columns), 3 repetitions per session.
//!
//! Run with `cargo bench -p nurse --bench clinic_view` (`-- --plans` also prints the plans).
//! Under `cargo test --all-targets` (no `--bench` argument) it runs once on 4 devices, a check
//! that it still works, not a figure.

#[path = "../tests/clinic_fill/mod.rs"]
mod clinic_fill;
#[path = "../tests/cluster/mod.rs"]
mod cluster;

use std::time::{Duration, Instant};

use nurse_clinic::view;

const PATIENTS_PER_DEVICE: i32 = 5;
const WEEKS_OF_HISTORY: i32 = 26;

fn main() {
    let plans = std::env::args().any(|a| a == "--plans");
    // `cargo bench` passes `--bench`; `cargo test` does not.
    let (devices_made, runs) = if std::env::args().any(|a| a == "--bench") {
        (200, 100)
    } else {
        (4, 3)
    };
    let cluster = cluster::shared();
    let db = cluster.new_database("bench_view");
    clinic_fill::init(&cluster, &db);
    let fill = Instant::now();
    let mut admin = cluster.admin(&db);
    for d in 0..devices_made {
        nurse_clinic::devices::add(&mut admin, &format!("bench-{d:03}")).expect("add-device");
    }
    admin
        .batch_execute(&format!(
            "INSERT INTO clinic.patients (id, device_id, pseudonym, arm, upper_arm_mm, forearm_mm)
             SELECT gen_random_uuid(), d.id, 'P-' || lpad(i::text, 3, '0'),
                    CASE WHEN i % 2 = 0 THEN 'left' ELSE 'right' END, 280 + i, 340 + i
             FROM clinic.devices d, generate_series(1, {PATIENTS_PER_DEVICE}) i;

             INSERT INTO clinic.sessions (id, device_id, device_seq, patient_id, exercise,
                 started_at, ended_at, stopped, reason, duration_s, planned_s, samples,
                 rms_error_mm, max_error_mm, summary, hand_mean_speed_mm_s,
                 hand_peak_speed_mm_s, hand_sparc, varone_motion, varone_levels,
                 varone_rms_error_deg, varone_rom_pronosupination_deg, varone_rom_deviation_deg,
                 varone_rom_flexion_deg, varone_sparc)
             SELECT gen_random_uuid(), h.device_id,
                    row_number() OVER (PARTITION BY h.device_id ORDER BY h.started_at),
                    h.patient_id, 'figure-eight', h.started_at, h.started_at + interval '70 s',
                    CASE WHEN h.j % 17 = 0 THEN 'estop' ELSE 'completed' END,
                    CASE WHEN h.j % 17 = 0 THEN 'button' END,
                    60, 60, 3000, h.rms, 3 * h.rms,
                    jsonb_build_object(
                        'exercise', 'figure-eight', 'duration_s', 60, 'planned_s', 60,
                        'samples', 3000, 'rms_error_mm', h.rms, 'max_error_mm', 3 * h.rms,
                        'stopped', 'completed', 'reason', null, 'log', 'logs/run.mcap',
                        'joints', jsonb_build_array(
                            jsonb_build_object('min_deg', 60, 'max_deg', 60 + 20 + h.j % 15,
                                'max_abs_vel_deg_s', 40, 'max_abs_acc_deg_s2', 200,
                                'peak_torque_nmm', 800, 'rms_acc_error_deg_s2', 3),
                            jsonb_build_object('min_deg', 20, 'max_deg', 20 + 15 + h.j % 10,
                                'max_abs_vel_deg_s', 35, 'max_abs_acc_deg_s2', 180,
                                'peak_torque_nmm', 700, 'rms_acc_error_deg_s2', 2.5)),
                        'bus', jsonb_build_object('bytes_per_s', 5400, 'wire_share', 0.47,
                                                  'exchanges_per_s', 200)),
                    40 + 10 * h.rms, 110 + 20 * h.rms, -1.5 - h.rms,
                    -- Every third session with VARONE on F (migration V5's figures).
                    CASE WHEN h.j % 3 = 0 THEN 'flexion' END,
                    CASE WHEN h.j % 3 = 0 THEN ARRAY[3, 2, 5] END,
                    CASE WHEN h.j % 3 = 0 THEN 2 * h.rms END,
                    CASE WHEN h.j % 3 = 0 THEN 4 + h.j % 3 END,
                    CASE WHEN h.j % 3 = 0 THEN 6 + h.j % 4 END,
                    CASE WHEN h.j % 3 = 0 THEN 30 + h.j % 15 END,
                    CASE WHEN h.j % 3 = 0 THEN -1.6 - h.rms END
             FROM (
                 SELECT p.id AS patient_id, p.device_id, j, 0.5 + random() AS rms,
                        now() - make_interval(secs => j * 7.0 * 86400 / k + random() * 3600)
                            AS started_at
                 FROM (SELECT id, device_id, 1 + abs(hashtext(id::text)) % 5 AS k
                       FROM clinic.patients) p,
                      generate_series(1, p.k * {WEEKS_OF_HISTORY}) j
             ) h;

             INSERT INTO clinic.session_repetitions (id, session_id, device_id, repetition,
                 duration_s, rms_error_mm, max_error_mm)
             SELECT gen_random_uuid(), s.id, s.device_id, r, 20, s.rms_error_mm,
                    s.max_error_mm
             FROM clinic.sessions s, generate_series(1, 3) r;"
        ))
        .expect("the bulk fill");
    // On its own: a batch of several statements is one transaction, and VACUUM needs none.
    admin
        .batch_execute(
            "VACUUM ANALYZE clinic.patients, clinic.sessions, clinic.session_repetitions, \
             clinic.devices",
        )
        .expect("vacuum");
    let counts = admin
        .query_one(
            "SELECT (SELECT count(*) FROM clinic.devices), (SELECT count(*) FROM clinic.patients),
                    (SELECT count(*) FROM clinic.sessions),
                    (SELECT count(*) FROM clinic.session_repetitions),
                    pg_database_size(current_database())",
            &[],
        )
        .unwrap();
    let (devices, patients, sessions, reps, bytes): (i64, i64, i64, i64, i64) = (
        counts.get(0),
        counts.get(1),
        counts.get(2),
        counts.get(3),
        counts.get(4),
    );
    eprintln!(
        "filled in {:.1} s: {devices} devices, {patients} patients, {sessions} sessions, \
         {reps} repetitions, database {} MB",
        fill.elapsed().as_secs_f64(),
        bytes >> 20
    );
    clinic_fill::therapist(&cluster, &db, "bench_therapist");
    let mut therapist = cluster.connect("bench_therapist", clinic_fill::THERAPIST_PASSWORD, &db);
    // As the interface's connections are.
    view::set_up(&mut therapist).unwrap();
    view::require_therapist(&mut therapist).expect("a therapist's login");

    // Warm the caches, then time each call.
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    for _ in 0..5 {
        view::dashboard(&mut therapist, view::DEFAULT_WEEKS).unwrap();
    }
    let t = timed(runs, || {
        let board = view::dashboard(&mut therapist, view::DEFAULT_WEEKS).unwrap();
        assert_eq!(board.patients.len() as i64, patients);
    });
    println!(
        "dashboard, {patients} patients on {devices} devices, {sessions} sessions, {} weeks, \
         {runs} runs: min {:.1} ms, median {:.1} ms, p95 {:.1} ms, max {:.1} ms",
        view::DEFAULT_WEEKS,
        ms(t[0]),
        ms(t[runs / 2]),
        ms(t[runs * 95 / 100]),
        ms(t[runs - 1])
    );
    let one = view::dashboard(&mut therapist, 1).unwrap().patients[0]
        .patient
        .id;
    let t = timed(runs, || drop(view::trend(&mut therapist, one).unwrap()));
    println!(
        "progress of one patient: median {:.2} ms, p95 {:.2} ms",
        ms(t[runs / 2]),
        ms(t[runs * 95 / 100])
    );
    let t = timed(runs, || {
        drop(view::latest_session(&mut therapist, one, view::Page::REPETITIONS).unwrap())
    });
    println!(
        "latest session of one patient: median {:.2} ms, p95 {:.2} ms",
        ms(t[runs / 2]),
        ms(t[runs * 95 / 100])
    );
    if plans {
        for line in view::dashboard_plans(&mut therapist, view::DEFAULT_WEEKS).unwrap() {
            println!("{line}");
        }
    }
}

/// The times of `runs` calls of `f`, sorted.
fn timed(runs: usize, mut f: impl FnMut()) -> Vec<Duration> {
    let mut times: Vec<Duration> = (0..runs)
        .map(|_| {
            let at = Instant::now();
            f();
            at.elapsed()
        })
        .collect();
    times.sort();
    times
}
