-- The clinic schema, version 5: VARONE where the people are (issue 28).
--
-- 1. A session carries what the device records of VARONE, the passive wrist on NURSE's end
--    point: the exercised joint, the resistance levels per joint, the RMS of the exercised
--    joint against its prescription, the range of motion per joint and the exercised joint's
--    SPARC; and of the arm, the hand's mean and peak speed over the exercise and its SPARC.
--    All of them NULL for a session without them (an arm-only session, one an older device
--    pushed, one of a store from before its own migration 5).
-- 2. A device pushes them through `clinic.push_session_v5`, V4's `push_session` with the new
--    figures: V4's function stays as it is, so that the call an older device makes (V4's
--    signature) is still accepted and writes the session without them.
-- 3. A patient's VARONE levels are a prescription the clinic sets and the device pulls, as the
--    exercises' are: `clinic.varone_prescriptions`, under V3's rules (a therapist writes under
--    its own name and amends or withdraws only its own; a device reads its own patients').

-- 1. The figures. The checks hold every row (the columns are new: no old row breaks them).

ALTER TABLE clinic.sessions
    ADD COLUMN varone_motion text
        CONSTRAINT sessions_varone_motion
        CHECK (varone_motion IN ('pronosupination', 'deviation', 'flexion')),
    -- [pronosupination, deviation, flexion], 0 (coils off) to 10 (full current).
    ADD COLUMN varone_levels integer[]
        CONSTRAINT sessions_varone_levels
        CHECK (cardinality(varone_levels) = 3 AND array_position(varone_levels, NULL) IS NULL
               AND 0 <= ALL (varone_levels) AND 10 >= ALL (varone_levels)),
    ADD COLUMN varone_rms_error_deg double precision
        CONSTRAINT sessions_varone_rms_error_deg
        CHECK (clinic.finite(varone_rms_error_deg) AND varone_rms_error_deg >= 0),
    ADD COLUMN varone_rom_pronosupination_deg double precision
        CONSTRAINT sessions_varone_rom_pronosupination_deg
        CHECK (clinic.finite(varone_rom_pronosupination_deg)
               AND varone_rom_pronosupination_deg >= 0),
    ADD COLUMN varone_rom_deviation_deg double precision
        CONSTRAINT sessions_varone_rom_deviation_deg
        CHECK (clinic.finite(varone_rom_deviation_deg) AND varone_rom_deviation_deg >= 0),
    ADD COLUMN varone_rom_flexion_deg double precision
        CONSTRAINT sessions_varone_rom_flexion_deg
        CHECK (clinic.finite(varone_rom_flexion_deg) AND varone_rom_flexion_deg >= 0),
    -- SPARC is never positive (0 is a motion without any arc).
    ADD COLUMN varone_sparc double precision
        CONSTRAINT sessions_varone_sparc
        CHECK (clinic.finite(varone_sparc) AND varone_sparc <= 0),
    ADD COLUMN hand_mean_speed_mm_s double precision
        CONSTRAINT sessions_hand_mean_speed_mm_s
        CHECK (clinic.finite(hand_mean_speed_mm_s) AND hand_mean_speed_mm_s >= 0),
    ADD COLUMN hand_peak_speed_mm_s double precision
        CONSTRAINT sessions_hand_peak_speed_mm_s
        CHECK (clinic.finite(hand_peak_speed_mm_s) AND hand_peak_speed_mm_s >= 0),
    ADD COLUMN hand_sparc double precision
        CONSTRAINT sessions_hand_sparc
        CHECK (clinic.finite(hand_sparc) AND hand_sparc <= 0),
    ADD CONSTRAINT sessions_varone_motion_and_levels
        CHECK ((varone_motion IS NULL) = (varone_levels IS NULL));

-- 2. A session with its figures, as V4's push_session (the same rules: the calling device's
-- rows only, a copy that is not newer changes nothing, a session without a number takes the
-- one after the device's last), with the VARONE and hand figures.
CREATE FUNCTION clinic.push_session_v5(p_id uuid, p_device_seq bigint, p_patient_id uuid,
                                       p_exercise text, p_started_at timestamptz,
                                       p_ended_at timestamptz, p_stopped text, p_reason text,
                                       p_duration_s double precision,
                                       p_planned_s double precision, p_samples bigint,
                                       p_rms_error_mm double precision,
                                       p_max_error_mm double precision, p_summary jsonb,
                                       p_varone_motion text, p_varone_levels integer[],
                                       p_varone_rms_error_deg double precision,
                                       p_varone_rom_deg double precision[],
                                       p_varone_sparc double precision,
                                       p_hand_mean_speed_mm_s double precision,
                                       p_hand_peak_speed_mm_s double precision,
                                       p_hand_sparc double precision,
                                       OUT device_seq bigint, OUT written boolean)
    LANGUAGE plpgsql SECURITY DEFINER SET search_path = pg_catalog, pg_temp
    AS $$
DECLARE
    device uuid := clinic.calling_device();
    seq bigint := p_device_seq;
    n integer;
BEGIN
    IF p_varone_rom_deg IS NOT NULL AND cardinality(p_varone_rom_deg) <> 3 THEN
        RAISE EXCEPTION USING ERRCODE = 'check_violation',
            CONSTRAINT = 'sessions_varone_rom_deg',
            MESSAGE = 'a VARONE range of motion is three figures, one per joint';
    END IF;
    PERFORM clinic.require_own('session', 'sessions', p_id, device, false);
    IF seq IS NULL THEN
        SELECT coalesce(max(s.device_seq), 0) + 1 INTO seq
            FROM clinic.sessions s WHERE s.device_id = device;
    END IF;
    INSERT INTO clinic.sessions AS s (id, device_id, device_seq, patient_id, exercise,
            started_at, ended_at, stopped, reason, duration_s, planned_s, samples,
            rms_error_mm, max_error_mm, summary, varone_motion, varone_levels,
            varone_rms_error_deg, varone_rom_pronosupination_deg, varone_rom_deviation_deg,
            varone_rom_flexion_deg, varone_sparc, hand_mean_speed_mm_s, hand_peak_speed_mm_s,
            hand_sparc)
        VALUES (p_id, device, seq, p_patient_id, p_exercise, p_started_at, p_ended_at,
            p_stopped, p_reason, p_duration_s, p_planned_s, p_samples, p_rms_error_mm,
            p_max_error_mm, p_summary, p_varone_motion, p_varone_levels,
            p_varone_rms_error_deg, p_varone_rom_deg[1], p_varone_rom_deg[2],
            p_varone_rom_deg[3], p_varone_sparc, p_hand_mean_speed_mm_s,
            p_hand_peak_speed_mm_s, p_hand_sparc)
        ON CONFLICT (id) DO UPDATE
            SET ended_at = EXCLUDED.ended_at, stopped = EXCLUDED.stopped,
                reason = EXCLUDED.reason, duration_s = EXCLUDED.duration_s,
                planned_s = EXCLUDED.planned_s, samples = EXCLUDED.samples,
                rms_error_mm = EXCLUDED.rms_error_mm, max_error_mm = EXCLUDED.max_error_mm,
                summary = EXCLUDED.summary, varone_motion = EXCLUDED.varone_motion,
                varone_levels = EXCLUDED.varone_levels,
                varone_rms_error_deg = EXCLUDED.varone_rms_error_deg,
                varone_rom_pronosupination_deg = EXCLUDED.varone_rom_pronosupination_deg,
                varone_rom_deviation_deg = EXCLUDED.varone_rom_deviation_deg,
                varone_rom_flexion_deg = EXCLUDED.varone_rom_flexion_deg,
                varone_sparc = EXCLUDED.varone_sparc,
                hand_mean_speed_mm_s = EXCLUDED.hand_mean_speed_mm_s,
                hand_peak_speed_mm_s = EXCLUDED.hand_peak_speed_mm_s,
                hand_sparc = EXCLUDED.hand_sparc, received_at = now()
            WHERE s.device_id = device
              AND (s.stopped = 'running' OR EXCLUDED.stopped <> 'running')
              AND (s.ended_at, s.stopped, s.reason, s.duration_s, s.samples, s.rms_error_mm,
                   s.max_error_mm, s.summary, s.varone_motion, s.varone_levels,
                   s.varone_rms_error_deg, s.varone_rom_pronosupination_deg,
                   s.varone_rom_deviation_deg, s.varone_rom_flexion_deg, s.varone_sparc,
                   s.hand_mean_speed_mm_s, s.hand_peak_speed_mm_s, s.hand_sparc)
                  IS DISTINCT FROM
                  (EXCLUDED.ended_at, EXCLUDED.stopped, EXCLUDED.reason, EXCLUDED.duration_s,
                   EXCLUDED.samples, EXCLUDED.rms_error_mm, EXCLUDED.max_error_mm,
                   EXCLUDED.summary, EXCLUDED.varone_motion, EXCLUDED.varone_levels,
                   EXCLUDED.varone_rms_error_deg, EXCLUDED.varone_rom_pronosupination_deg,
                   EXCLUDED.varone_rom_deviation_deg, EXCLUDED.varone_rom_flexion_deg,
                   EXCLUDED.varone_sparc, EXCLUDED.hand_mean_speed_mm_s,
                   EXCLUDED.hand_peak_speed_mm_s, EXCLUDED.hand_sparc);
    GET DIAGNOSTICS n = ROW_COUNT;
    written := n > 0;
    PERFORM clinic.require_own('session', 'sessions', p_id, device, NOT written);
    SELECT s.device_seq INTO device_seq FROM clinic.sessions s WHERE s.id = p_id;
END
$$;

REVOKE ALL ON FUNCTION
    clinic.push_session_v5(uuid, bigint, uuid, text, timestamptz, timestamptz, text, text,
                           double precision, double precision, bigint, double precision,
                           double precision, jsonb, text, integer[], double precision,
                           double precision[], double precision, double precision,
                           double precision, double precision)
    FROM PUBLIC;
GRANT EXECUTE ON FUNCTION
    clinic.push_session_v5(uuid, bigint, uuid, text, timestamptz, timestamptz, text, text,
                           double precision, double precision, bigint, double precision,
                           double precision, jsonb, text, integer[], double precision,
                           double precision[], double precision, double precision,
                           double precision, double precision)
    TO nurse_device;

-- 3. VARONE's prescriptions: a patient's levels per joint, set by a therapist, read by the
-- patient's device, which plays the latest.
CREATE TABLE clinic.varone_prescriptions (
    id uuid PRIMARY KEY DEFAULT gen_random_uuid(),
    patient_id uuid NOT NULL REFERENCES clinic.patients (id),
    pronosupination integer NOT NULL CHECK (pronosupination BETWEEN 0 AND 10),
    deviation integer NOT NULL CHECK (deviation BETWEEN 0 AND 10),
    flexion integer NOT NULL CHECK (flexion BETWEEN 0 AND 10),
    prescribed_by name NOT NULL DEFAULT current_user,
    created_at timestamptz NOT NULL DEFAULT now()
);
CREATE INDEX varone_prescriptions_by_patient
    ON clinic.varone_prescriptions (patient_id, created_at);
ALTER TABLE clinic.varone_prescriptions ENABLE ROW LEVEL SECURITY;

GRANT SELECT ON clinic.varone_prescriptions TO nurse_device;
GRANT SELECT, INSERT, UPDATE, DELETE ON clinic.varone_prescriptions TO nurse_therapist;

CREATE POLICY device_reads ON clinic.varone_prescriptions FOR SELECT TO nurse_device
    USING (patient_id IN (
        SELECT id FROM clinic.patients WHERE device_id = (SELECT clinic.current_device())
    ));
CREATE POLICY therapist_reads ON clinic.varone_prescriptions FOR SELECT TO nurse_therapist
    USING (true);
CREATE POLICY therapist_prescribes ON clinic.varone_prescriptions FOR INSERT TO nurse_therapist
    WITH CHECK (prescribed_by = current_user);
CREATE POLICY therapist_amends ON clinic.varone_prescriptions FOR UPDATE TO nurse_therapist
    USING (prescribed_by = current_user)
    WITH CHECK (prescribed_by = current_user);
CREATE POLICY therapist_withdraws ON clinic.varone_prescriptions FOR DELETE TO nurse_therapist
    USING (prescribed_by = current_user);
