-- The clinic schema, version 3: a prescription carries its real author, and the indexes the
-- therapist's view (`nurse-ctl ui --clinic`) reads through.
--
-- V2 let a therapist write any name into `prescribed_by` (`WITH CHECK (true)`): one therapist
-- could file a prescription under a colleague's name. Now the database itself holds it to the
-- connected role: a therapist writes prescriptions as itself only, and amends or withdraws only
-- its own. Every therapist still reads every prescription.

DROP POLICY therapist_prescribes ON clinic.prescriptions;

CREATE POLICY therapist_reads ON clinic.prescriptions FOR SELECT TO nurse_therapist
    USING (true);
CREATE POLICY therapist_prescribes ON clinic.prescriptions FOR INSERT TO nurse_therapist
    WITH CHECK (prescribed_by = current_user);
CREATE POLICY therapist_amends ON clinic.prescriptions FOR UPDATE TO nurse_therapist
    USING (prescribed_by = current_user)
    WITH CHECK (prescribed_by = current_user);
CREATE POLICY therapist_withdraws ON clinic.prescriptions FOR DELETE TO nurse_therapist
    USING (prescribed_by = current_user);

-- A patient's history in the device's order (its session numbers, not its clock): the latest
-- session and the trend charts read it from the newest end.
CREATE INDEX sessions_by_patient_seq ON clinic.sessions (patient_id, device_seq DESC);

-- The sessions of the last weeks across every patient (sessions per week on the dashboard).
CREATE INDEX sessions_by_start ON clinic.sessions (started_at, patient_id);
