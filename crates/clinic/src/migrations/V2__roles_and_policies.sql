-- The clinic schema, version 2: who may do what, enforced by the database itself.
--
-- nurse_device: the group role of every device's login role (`nurse-ctl clinic add-device`).
--   A device reads and writes only its own patients, sessions, repetitions and logs, and reads
--   only the prescriptions of its own patients: each policy is keyed on clinic.current_device(),
--   the device whose role is connected.
-- nurse_therapist: the group role a clinic grants to its therapists' logins. It reads
--   everything and writes prescriptions only.
-- Both are NOLOGIN and cluster-wide (PostgreSQL roles belong to the cluster, not to one
-- database). The administrator that runs `clinic init` owns the schema and its tables and is
-- not subject to these policies; nothing else needs to run as it.
-- A migration that adds a table adds its grants and policies with it.

DO $$
BEGIN
    CREATE ROLE nurse_device NOLOGIN;
EXCEPTION
    -- Made by an earlier init of this or another clinic database of the cluster.
    WHEN duplicate_object OR unique_violation THEN NULL;
END
$$;

DO $$
BEGIN
    CREATE ROLE nurse_therapist NOLOGIN;
EXCEPTION
    WHEN duplicate_object OR unique_violation THEN NULL;
END
$$;

-- Only the clinic's roles (and the database's owner) may connect to the clinic's database.
DO $$
BEGIN
    EXECUTE format('REVOKE CONNECT, TEMPORARY ON DATABASE %I FROM PUBLIC', current_database());
    EXECUTE format('GRANT CONNECT ON DATABASE %I TO nurse_device, nurse_therapist',
                   current_database());
END
$$;

GRANT USAGE ON SCHEMA clinic TO nurse_device, nurse_therapist;
-- The migrations' history (made by refinery before V1): a device and the clinic's view check
-- the schema's version before they read or write.
GRANT SELECT ON clinic.schema_history TO nurse_device, nurse_therapist;

GRANT SELECT ON clinic.devices, clinic.prescriptions TO nurse_device;
GRANT SELECT, INSERT, UPDATE
    ON clinic.patients, clinic.sessions, clinic.session_repetitions, clinic.session_logs
    TO nurse_device;

GRANT SELECT ON ALL TABLES IN SCHEMA clinic TO nurse_therapist;
GRANT INSERT, UPDATE, DELETE ON clinic.prescriptions TO nurse_therapist;

-- `(SELECT clinic.current_device())` is evaluated once per statement, not once per row.

CREATE POLICY device_self ON clinic.devices FOR SELECT TO nurse_device
    USING (role_name = current_user);
CREATE POLICY therapist_reads ON clinic.devices FOR SELECT TO nurse_therapist
    USING (true);

CREATE POLICY device_own ON clinic.patients FOR ALL TO nurse_device
    USING (device_id = (SELECT clinic.current_device()))
    WITH CHECK (device_id = (SELECT clinic.current_device()));
CREATE POLICY therapist_reads ON clinic.patients FOR SELECT TO nurse_therapist
    USING (true);

CREATE POLICY device_reads ON clinic.prescriptions FOR SELECT TO nurse_device
    USING (patient_id IN (
        SELECT id FROM clinic.patients WHERE device_id = (SELECT clinic.current_device())
    ));
CREATE POLICY therapist_prescribes ON clinic.prescriptions FOR ALL TO nurse_therapist
    USING (true) WITH CHECK (true);

CREATE POLICY device_own ON clinic.sessions FOR ALL TO nurse_device
    USING (device_id = (SELECT clinic.current_device()))
    WITH CHECK (device_id = (SELECT clinic.current_device()));
CREATE POLICY therapist_reads ON clinic.sessions FOR SELECT TO nurse_therapist
    USING (true);

CREATE POLICY device_own ON clinic.session_repetitions FOR ALL TO nurse_device
    USING (device_id = (SELECT clinic.current_device()))
    WITH CHECK (device_id = (SELECT clinic.current_device()));
CREATE POLICY therapist_reads ON clinic.session_repetitions FOR SELECT TO nurse_therapist
    USING (true);

CREATE POLICY device_own ON clinic.session_logs FOR ALL TO nurse_device
    USING (device_id = (SELECT clinic.current_device()))
    WITH CHECK (device_id = (SELECT clinic.current_device()));
CREATE POLICY therapist_reads ON clinic.session_logs FOR SELECT TO nurse_therapist
    USING (true);
