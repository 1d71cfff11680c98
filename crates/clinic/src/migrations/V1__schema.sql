-- The clinic schema, version 1: devices, patients, prescriptions, sessions with their figures
-- per run and per repetition, and the runs' MCAP logs. Every record carries a UUID, so that a
-- device's push is idempotent. Row-level security is switched on here and its policies are in
-- V2. The schema `clinic` itself is made by `nurse-ctl clinic init` before the migrations run
-- (their history table lives in it). Never edit a migration that has shipped: add one.

-- One row per registered device; `role_name` is the database role it logs in as.
CREATE TABLE clinic.devices (
    id uuid PRIMARY KEY DEFAULT gen_random_uuid(),
    name text NOT NULL UNIQUE CHECK (name ~ '^[a-z0-9_-]{1,32}$'),
    role_name name NOT NULL UNIQUE,
    created_at timestamptz NOT NULL DEFAULT now(),
    revoked_at timestamptz
);

-- The device the connected role belongs to, NULL for any other role (a therapist, the
-- administrator) and for a revoked device. Every policy on a device's rows is keyed on it.
CREATE FUNCTION clinic.current_device() RETURNS uuid
    LANGUAGE sql STABLE
    AS $$ SELECT id FROM clinic.devices WHERE role_name = current_user AND revoked_at IS NULL $$;

-- Patients are pseudonymous: the id the device knows them by, never a name or notes.
CREATE TABLE clinic.patients (
    id uuid PRIMARY KEY,
    device_id uuid NOT NULL DEFAULT clinic.current_device() REFERENCES clinic.devices (id),
    pseudonym text NOT NULL CHECK (pseudonym ~ '^[A-Za-z0-9_-]{1,32}$'),
    arm text NOT NULL CHECK (arm IN ('left', 'right')),
    upper_arm_mm double precision NOT NULL CHECK (upper_arm_mm > 0),
    forearm_mm double precision NOT NULL CHECK (forearm_mm > 0),
    created_at timestamptz NOT NULL DEFAULT now(),
    updated_at timestamptz NOT NULL DEFAULT now(),
    UNIQUE (device_id, pseudonym),
    -- The target of the composite keys below: a row of a device refers only to that device's
    -- patient.
    UNIQUE (id, device_id)
);

-- Set by the clinic, read by the device that treats the patient.
CREATE TABLE clinic.prescriptions (
    id uuid PRIMARY KEY DEFAULT gen_random_uuid(),
    patient_id uuid NOT NULL REFERENCES clinic.patients (id),
    exercise text NOT NULL CHECK (length(exercise) BETWEEN 1 AND 64),
    scale double precision NOT NULL DEFAULT 1.0 CHECK (scale > 0),
    center_x_mm double precision,
    center_y_mm double precision,
    duration_s double precision CHECK (duration_s > 0),
    repetitions integer NOT NULL DEFAULT 1 CHECK (repetitions BETWEEN 1 AND 1000),
    prescribed_by name NOT NULL DEFAULT current_user,
    created_at timestamptz NOT NULL DEFAULT now(),
    CHECK ((center_x_mm IS NULL) = (center_y_mm IS NULL))
);
CREATE INDEX prescriptions_by_patient ON clinic.prescriptions (patient_id, created_at);

-- One row per run on a device, with the run's figures. `device_seq` is the session's number on
-- the device: the order of a device's history, whatever its clock said.
CREATE TABLE clinic.sessions (
    id uuid PRIMARY KEY,
    device_id uuid NOT NULL DEFAULT clinic.current_device() REFERENCES clinic.devices (id),
    device_seq bigint NOT NULL CHECK (device_seq > 0),
    patient_id uuid,
    exercise text NOT NULL CHECK (length(exercise) BETWEEN 1 AND 64),
    started_at timestamptz NOT NULL,
    ended_at timestamptz,
    stopped text NOT NULL CHECK (stopped IN ('running', 'completed', 'estop', 'fault')),
    reason text,
    duration_s double precision CHECK (duration_s >= 0),
    planned_s double precision CHECK (planned_s >= 0),
    samples bigint CHECK (samples >= 0),
    rms_error_mm double precision CHECK (rms_error_mm >= 0),
    max_error_mm double precision CHECK (max_error_mm >= 0),
    -- The run's whole result as the device reported it (the motors' figures among them).
    summary jsonb,
    received_at timestamptz NOT NULL DEFAULT now(),
    UNIQUE (device_id, device_seq),
    UNIQUE (id, device_id),
    FOREIGN KEY (patient_id, device_id) REFERENCES clinic.patients (id, device_id)
);
CREATE INDEX sessions_by_patient ON clinic.sessions (patient_id, started_at);

-- The figures of each repetition of a run.
CREATE TABLE clinic.session_repetitions (
    id uuid PRIMARY KEY,
    session_id uuid NOT NULL,
    device_id uuid NOT NULL DEFAULT clinic.current_device(),
    repetition integer NOT NULL CHECK (repetition >= 1),
    duration_s double precision CHECK (duration_s >= 0),
    rms_error_mm double precision CHECK (rms_error_mm >= 0),
    max_error_mm double precision CHECK (max_error_mm >= 0),
    UNIQUE (session_id, repetition),
    FOREIGN KEY (session_id, device_id) REFERENCES clinic.sessions (id, device_id)
);

-- A run's MCAP log, when the device sends it: at most 64 MiB (a device's configuration sets
-- its own, lower, limit).
CREATE TABLE clinic.session_logs (
    id uuid PRIMARY KEY,
    session_id uuid NOT NULL UNIQUE,
    device_id uuid NOT NULL DEFAULT clinic.current_device(),
    mcap bytea NOT NULL CHECK (octet_length(mcap) <= 67108864),
    received_at timestamptz NOT NULL DEFAULT now(),
    FOREIGN KEY (session_id, device_id) REFERENCES clinic.sessions (id, device_id)
);

ALTER TABLE clinic.devices ENABLE ROW LEVEL SECURITY;
ALTER TABLE clinic.patients ENABLE ROW LEVEL SECURITY;
ALTER TABLE clinic.prescriptions ENABLE ROW LEVEL SECURITY;
ALTER TABLE clinic.sessions ENABLE ROW LEVEL SECURITY;
ALTER TABLE clinic.session_repetitions ENABLE ROW LEVEL SECURITY;
ALTER TABLE clinic.session_logs ENABLE ROW LEVEL SECURITY;
