-- The clinic schema, version 4: one misbehaving device can no longer hold up the clinic, and
-- what it sends is held to the device's own bounds (issue 29).
--
-- 1. A device writes through the functions below only. V2 gave `nurse_device` INSERT and
--    UPDATE on its tables, and UPDATE is enough for `LOCK TABLE clinic.sessions IN ACCESS
--    EXCLUSIVE MODE`: one device's login could stop every other device's sync and the
--    therapists' view. Now the device roles have no write privilege on any table (SELECT under
--    row-level security only, which allows no lock but ACCESS SHARE), and the functions, which
--    run as the schema's owner (SECURITY DEFINER), write the calling device's own rows and
--    nothing else: the owner is not held by row-level security, so each function checks the
--    owner of the record itself.
-- 2. Finite figures only: PostgreSQL orders NaN above every number, so `NaN > 0` is true and
--    V1's checks took NaN and Infinity. A repetition's number is held to the device's bounds
--    (1 to 1000, `preflight::MAX_REPETITIONS`), a session's summary and reason to a size. The
--    new checks are NOT VALID: they hold every row written from now on, and a clinic with old
--    rows that break them still migrates.
-- 3. A device's role name says nothing of the device: `nurse_device_` and 16 random hex digits
--    (every role of a cluster sees every role's name in pg_roles). The device's name stays in
--    `clinic.devices`, whose `name` column devices cannot read. Existing device roles are
--    renamed here; a SCRAM password survives the rename (`clinic init` prints the new names).
-- 4. Every device role gets lock, statement and idle-in-transaction timeouts as its defaults.

-- 2. Finite figures.

-- Whether `x` is a finite number (NULL for NULL, which a check lets through).
CREATE FUNCTION clinic.finite(x double precision) RETURNS boolean
    LANGUAGE sql IMMUTABLE PARALLEL SAFE
    AS $$ SELECT x > '-Infinity'::double precision AND x < 'Infinity'::double precision $$;

ALTER TABLE clinic.patients
    ADD CONSTRAINT patients_upper_arm_mm_finite CHECK (clinic.finite(upper_arm_mm)) NOT VALID,
    ADD CONSTRAINT patients_forearm_mm_finite CHECK (clinic.finite(forearm_mm)) NOT VALID;

ALTER TABLE clinic.prescriptions
    ADD CONSTRAINT prescriptions_scale_finite CHECK (clinic.finite(scale)) NOT VALID,
    ADD CONSTRAINT prescriptions_center_finite
        CHECK (clinic.finite(center_x_mm) AND clinic.finite(center_y_mm)) NOT VALID,
    ADD CONSTRAINT prescriptions_duration_s_finite CHECK (clinic.finite(duration_s)) NOT VALID;

ALTER TABLE clinic.sessions
    ADD CONSTRAINT sessions_duration_s_finite CHECK (clinic.finite(duration_s)) NOT VALID,
    ADD CONSTRAINT sessions_planned_s_finite CHECK (clinic.finite(planned_s)) NOT VALID,
    ADD CONSTRAINT sessions_rms_error_mm_finite CHECK (clinic.finite(rms_error_mm)) NOT VALID,
    ADD CONSTRAINT sessions_max_error_mm_finite CHECK (clinic.finite(max_error_mm)) NOT VALID,
    ADD CONSTRAINT sessions_reason_length CHECK (length(reason) <= 1000) NOT VALID,
    ADD CONSTRAINT sessions_summary_size CHECK (octet_length(summary::text) <= 1048576) NOT VALID;

ALTER TABLE clinic.session_repetitions
    ADD CONSTRAINT session_repetitions_repetition_bound CHECK (repetition <= 1000) NOT VALID,
    ADD CONSTRAINT session_repetitions_duration_s_finite CHECK (clinic.finite(duration_s)) NOT VALID,
    ADD CONSTRAINT session_repetitions_rms_error_mm_finite
        CHECK (clinic.finite(rms_error_mm)) NOT VALID,
    ADD CONSTRAINT session_repetitions_max_error_mm_finite
        CHECK (clinic.finite(max_error_mm)) NOT VALID;

-- 1. Device writes through functions.

REVOKE INSERT, UPDATE
    ON clinic.patients, clinic.sessions, clinic.session_repetitions, clinic.session_logs
    FROM nurse_device;
-- A device reads its own row of `devices` (row-level security) for `current_device()`, but not
-- its name.
REVOKE SELECT ON clinic.devices FROM nurse_device;
GRANT SELECT (id, role_name, revoked_at) ON clinic.devices TO nurse_device;

-- The device whose login is connected (inside a SECURITY DEFINER function `current_user` is the
-- owner, `session_user` the login), or an error: every write function starts with it.
CREATE FUNCTION clinic.calling_device() RETURNS uuid
    LANGUAGE plpgsql STABLE SECURITY DEFINER SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    device uuid;
BEGIN
    SELECT id INTO device FROM clinic.devices
        WHERE role_name = session_user AND revoked_at IS NULL;
    IF device IS NULL THEN
        RAISE EXCEPTION USING ERRCODE = 'insufficient_privilege',
            MESSAGE = format('role %s is not a registered device', session_user);
    END IF;
    RETURN device;
END
$$;

-- Refuses record `id` of `clinic.<tbl>` (a `what`) if another device holds it, and, with
-- `must_exist` (after a write that changed nothing), if `device` does not hold it either.
CREATE FUNCTION clinic.require_own(what text, tbl text, id uuid, device uuid, must_exist boolean)
    RETURNS void
    LANGUAGE plpgsql SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    owner uuid;
BEGIN
    EXECUTE format('SELECT device_id FROM clinic.%I WHERE id = $1', tbl) INTO owner USING id;
    IF owner <> device OR (must_exist AND owner IS DISTINCT FROM device) THEN
        RAISE EXCEPTION USING ERRCODE = 'insufficient_privilege',
            MESSAGE = format('%s %s is another device''s record', what, id);
    END IF;
END
$$;

-- A patient of the calling device, new or with its figures changed; whether a row was written.
CREATE FUNCTION clinic.push_patient(p_id uuid, p_pseudonym text, p_arm text,
                                    p_upper_arm_mm double precision,
                                    p_forearm_mm double precision)
    RETURNS boolean
    LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    device uuid := clinic.calling_device();
    n integer;
BEGIN
    PERFORM clinic.require_own('patient', 'patients', p_id, device, false);
    INSERT INTO clinic.patients AS p (id, device_id, pseudonym, arm, upper_arm_mm, forearm_mm)
        VALUES (p_id, device, p_pseudonym, p_arm, p_upper_arm_mm, p_forearm_mm)
        ON CONFLICT (id) DO UPDATE
            SET arm = EXCLUDED.arm, upper_arm_mm = EXCLUDED.upper_arm_mm,
                forearm_mm = EXCLUDED.forearm_mm, updated_at = now()
            WHERE p.device_id = device
              AND (p.arm, p.upper_arm_mm, p.forearm_mm)
                  IS DISTINCT FROM (EXCLUDED.arm, EXCLUDED.upper_arm_mm, EXCLUDED.forearm_mm);
    GET DIAGNOSTICS n = ROW_COUNT;
    PERFORM clinic.require_own('patient', 'patients', p_id, device, n = 0);
    RETURN n > 0;
END
$$;

-- A session of the calling device: new, or a newer copy of it (a copy that is not newer
-- changes nothing: an ended session stays ended, the same copy twice is written once). A
-- session without a number takes the one after the device's last; a session the clinic has
-- keeps its own. Returns the session's number and whether its row was written.
CREATE FUNCTION clinic.push_session(p_id uuid, p_device_seq bigint, p_patient_id uuid,
                                    p_exercise text, p_started_at timestamptz,
                                    p_ended_at timestamptz, p_stopped text, p_reason text,
                                    p_duration_s double precision,
                                    p_planned_s double precision, p_samples bigint,
                                    p_rms_error_mm double precision,
                                    p_max_error_mm double precision, p_summary jsonb,
                                    OUT device_seq bigint, OUT written boolean)
    LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    device uuid := clinic.calling_device();
    seq bigint := p_device_seq;
    n integer;
BEGIN
    PERFORM clinic.require_own('session', 'sessions', p_id, device, false);
    IF seq IS NULL THEN
        SELECT coalesce(max(s.device_seq), 0) + 1 INTO seq
            FROM clinic.sessions s WHERE s.device_id = device;
    END IF;
    INSERT INTO clinic.sessions AS s (id, device_id, device_seq, patient_id, exercise,
            started_at, ended_at, stopped, reason, duration_s, planned_s, samples,
            rms_error_mm, max_error_mm, summary)
        VALUES (p_id, device, seq, p_patient_id, p_exercise, p_started_at, p_ended_at,
            p_stopped, p_reason, p_duration_s, p_planned_s, p_samples, p_rms_error_mm,
            p_max_error_mm, p_summary)
        ON CONFLICT (id) DO UPDATE
            SET ended_at = EXCLUDED.ended_at, stopped = EXCLUDED.stopped,
                reason = EXCLUDED.reason, duration_s = EXCLUDED.duration_s,
                planned_s = EXCLUDED.planned_s, samples = EXCLUDED.samples,
                rms_error_mm = EXCLUDED.rms_error_mm, max_error_mm = EXCLUDED.max_error_mm,
                summary = EXCLUDED.summary, received_at = now()
            WHERE s.device_id = device
              AND (s.stopped = 'running' OR EXCLUDED.stopped <> 'running')
              AND (s.ended_at, s.stopped, s.reason, s.duration_s, s.samples, s.rms_error_mm,
                   s.max_error_mm, s.summary)
                  IS DISTINCT FROM
                  (EXCLUDED.ended_at, EXCLUDED.stopped, EXCLUDED.reason, EXCLUDED.duration_s,
                   EXCLUDED.samples, EXCLUDED.rms_error_mm, EXCLUDED.max_error_mm,
                   EXCLUDED.summary);
    GET DIAGNOSTICS n = ROW_COUNT;
    written := n > 0;
    PERFORM clinic.require_own('session', 'sessions', p_id, device, NOT written);
    SELECT s.device_seq INTO device_seq FROM clinic.sessions s WHERE s.id = p_id;
END
$$;

-- A repetition of one of the calling device's sessions, new or with its figures changed.
CREATE FUNCTION clinic.push_repetition(p_id uuid, p_session_id uuid, p_repetition integer,
                                       p_duration_s double precision,
                                       p_rms_error_mm double precision,
                                       p_max_error_mm double precision)
    RETURNS boolean
    LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    device uuid := clinic.calling_device();
    n integer;
BEGIN
    PERFORM clinic.require_own('repetition', 'session_repetitions', p_id, device, false);
    -- The composite foreign key takes only a session of this device.
    INSERT INTO clinic.session_repetitions AS r (id, session_id, device_id, repetition,
            duration_s, rms_error_mm, max_error_mm)
        VALUES (p_id, p_session_id, device, p_repetition, p_duration_s, p_rms_error_mm,
            p_max_error_mm)
        ON CONFLICT (id) DO UPDATE
            SET duration_s = EXCLUDED.duration_s, rms_error_mm = EXCLUDED.rms_error_mm,
                max_error_mm = EXCLUDED.max_error_mm
            WHERE r.device_id = device
              AND (r.duration_s, r.rms_error_mm, r.max_error_mm)
                  IS DISTINCT FROM
                  (EXCLUDED.duration_s, EXCLUDED.rms_error_mm, EXCLUDED.max_error_mm);
    GET DIAGNOSTICS n = ROW_COUNT;
    PERFORM clinic.require_own('repetition', 'session_repetitions', p_id, device, n = 0);
    RETURN n > 0;
END
$$;

-- The MCAP log of one of the calling device's sessions, written once.
CREATE FUNCTION clinic.push_log(p_id uuid, p_session_id uuid, p_mcap bytea)
    RETURNS boolean
    LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    device uuid := clinic.calling_device();
    n integer;
BEGIN
    PERFORM clinic.require_own('log', 'session_logs', p_id, device, false);
    INSERT INTO clinic.session_logs (id, session_id, device_id, mcap)
        VALUES (p_id, p_session_id, device, p_mcap)
        ON CONFLICT (id) DO NOTHING;
    GET DIAGNOSTICS n = ROW_COUNT;
    PERFORM clinic.require_own('log', 'session_logs', p_id, device, n = 0);
    RETURN n > 0;
END
$$;

-- Functions are executable by PUBLIC unless revoked.
REVOKE ALL ON FUNCTION clinic.calling_device(),
    clinic.require_own(text, text, uuid, uuid, boolean),
    clinic.push_patient(uuid, text, text, double precision, double precision),
    clinic.push_session(uuid, bigint, uuid, text, timestamptz, timestamptz, text, text,
                        double precision, double precision, bigint, double precision,
                        double precision, jsonb),
    clinic.push_repetition(uuid, uuid, integer, double precision, double precision,
                           double precision),
    clinic.push_log(uuid, uuid, bytea)
    FROM PUBLIC;
GRANT EXECUTE ON FUNCTION
    clinic.push_patient(uuid, text, text, double precision, double precision),
    clinic.push_session(uuid, bigint, uuid, text, timestamptz, timestamptz, text, text,
                        double precision, double precision, bigint, double precision,
                        double precision, jsonb),
    clinic.push_repetition(uuid, uuid, integer, double precision, double precision,
                           double precision),
    clinic.push_log(uuid, uuid, bytea)
    TO nurse_device;

-- 3 and 4. Device roles renamed to names that say nothing of the device, with timeouts.
DO $$
DECLARE
    d record;
    fresh text;
BEGIN
    FOR d IN SELECT id, role_name FROM clinic.devices ORDER BY created_at, id LOOP
        IF EXISTS (SELECT 1 FROM pg_roles WHERE rolname = d.role_name) THEN
            LOOP
                fresh := 'nurse_device_' || substr(replace(gen_random_uuid()::text, '-', ''), 1, 16);
                EXIT WHEN NOT EXISTS (SELECT 1 FROM pg_roles WHERE rolname = fresh);
            END LOOP;
            EXECUTE format('ALTER ROLE %I RENAME TO %I', d.role_name, fresh);
            EXECUTE format('ALTER ROLE %I SET lock_timeout = %L', fresh, '5s');
            EXECUTE format('ALTER ROLE %I SET statement_timeout = %L', fresh, '60s');
            EXECUTE format('ALTER ROLE %I SET idle_in_transaction_session_timeout = %L',
                           fresh, '60s');
            UPDATE clinic.devices SET role_name = fresh WHERE id = d.id;
        END IF;
    END LOOP;
END
$$;
