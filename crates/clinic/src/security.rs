//! The check that the clinic database still holds the rules its migrations made, run before a
//! device syncs and before the therapists' view serves anything: row-level security switched
//! on for every clinic table, exactly the policies of migrations V2, V3 and V5, exactly the
//! functions of the migrations (the one every device policy is keyed on, and those of V4 and
//! V5 the devices write through, as their text in the migrations says), and no write privilege on a
//! table for the devices. A table owner can switch row-level
//! security off or rewrite a policy with one statement, and nothing else would notice: devices
//! would then read each other's rows.
//!
//! The check reads the catalogues only (every role may), in one transaction with the search
//! path set to `pg_catalog`, so that the server prints every expression fully qualified.

use postgres::Client;

use super::ClinicError;
use super::devices::{DEVICE_GROUP, THERAPIST_GROUP};

/// The clinic tables under row-level security (every table but the migrations' history).
pub const TABLES: [&str; 7] = [
    "devices",
    "patients",
    "prescriptions",
    "sessions",
    "session_repetitions",
    "session_logs",
    "varone_prescriptions",
];

/// A device's own rows: the `USING` and `WITH CHECK` of every `device_own` policy.
const OWN_DEVICE: &str = "(device_id = ( SELECT clinic.current_device() AS current_device))";

/// Of a therapist's own prescriptions.
const OWN_PRESCRIPTION: &str = "(prescribed_by = CURRENT_USER)";

/// One policy as `pg_policies` shows it: table, name, command, role, `USING`, `WITH CHECK`
/// (whitespace collapsed; all permissive).
type Policy = (
    &'static str,
    &'static str,
    &'static str,
    &'static str,
    Option<&'static str>,
    Option<&'static str>,
);

/// A device's own patients' prescriptions (V2's `device_reads`, and V5's for VARONE's).
const OWN_PATIENTS: &str = "(patient_id IN ( SELECT patients.id FROM clinic.patients WHERE \
     (patients.device_id = ( SELECT clinic.current_device() AS current_device))))";

/// The policies of this build's schema, by table and name, but for each table's
/// `therapist_reads` ([`therapist_reads`]).
const POLICIES: [Policy; 13] = [
    (
        "devices",
        "device_self",
        "SELECT",
        "nurse_device",
        Some("(role_name = CURRENT_USER)"),
        None,
    ),
    (
        "patients",
        "device_own",
        "ALL",
        "nurse_device",
        Some(OWN_DEVICE),
        Some(OWN_DEVICE),
    ),
    (
        "prescriptions",
        "device_reads",
        "SELECT",
        "nurse_device",
        Some(OWN_PATIENTS),
        None,
    ),
    (
        "prescriptions",
        "therapist_amends",
        "UPDATE",
        "nurse_therapist",
        Some(OWN_PRESCRIPTION),
        Some(OWN_PRESCRIPTION),
    ),
    (
        "prescriptions",
        "therapist_prescribes",
        "INSERT",
        "nurse_therapist",
        None,
        Some(OWN_PRESCRIPTION),
    ),
    (
        "prescriptions",
        "therapist_withdraws",
        "DELETE",
        "nurse_therapist",
        Some(OWN_PRESCRIPTION),
        None,
    ),
    (
        "session_logs",
        "device_own",
        "ALL",
        "nurse_device",
        Some(OWN_DEVICE),
        Some(OWN_DEVICE),
    ),
    (
        "session_repetitions",
        "device_own",
        "ALL",
        "nurse_device",
        Some(OWN_DEVICE),
        Some(OWN_DEVICE),
    ),
    (
        "sessions",
        "device_own",
        "ALL",
        "nurse_device",
        Some(OWN_DEVICE),
        Some(OWN_DEVICE),
    ),
    (
        "varone_prescriptions",
        "device_reads",
        "SELECT",
        "nurse_device",
        Some(OWN_PATIENTS),
        None,
    ),
    (
        "varone_prescriptions",
        "therapist_amends",
        "UPDATE",
        "nurse_therapist",
        Some(OWN_PRESCRIPTION),
        Some(OWN_PRESCRIPTION),
    ),
    (
        "varone_prescriptions",
        "therapist_prescribes",
        "INSERT",
        "nurse_therapist",
        None,
        Some(OWN_PRESCRIPTION),
    ),
    (
        "varone_prescriptions",
        "therapist_withdraws",
        "DELETE",
        "nurse_therapist",
        Some(OWN_PRESCRIPTION),
        None,
    ),
];

/// One of the schema's functions as its migrations define it.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Function {
    name: String,
    /// Between the `$$`.
    body: String,
    /// Runs as its owner (SECURITY DEFINER).
    definer: bool,
    /// Its settings as `pg_proc.proconfig` shows them (`search_path=...`), if any.
    config: Option<Vec<String>>,
}

/// The schema's functions as its migrations define them. A later definition replaces an
/// earlier one.
fn functions() -> Vec<Function> {
    let mut found: Vec<Function> = Vec::new();
    for sql in super::schema::migrations_sql() {
        for part in sql.split("CREATE FUNCTION clinic.").skip(1) {
            let (Some(name), Some((header, rest))) =
                (part.split('(').next(), part.split_once("$$"))
            else {
                continue;
            };
            let Some((body, _)) = rest.split_once("$$") else {
                continue;
            };
            let config = header.split_once("SET search_path = ").map(|(_, path)| {
                let path = path.split("AS").next().unwrap_or_default();
                vec![format!("search_path={}", collapse(path))]
            });
            found.retain(|f| f.name != name);
            found.push(Function {
                name: name.to_owned(),
                body: body.to_owned(),
                definer: header.contains("SECURITY DEFINER"),
                config,
            });
        }
    }
    found
}

/// Who but the owner may run function `name` (migration V4's `REVOKE ... FROM PUBLIC` and
/// `GRANT EXECUTE ... TO nurse_device`; V1's functions keep PostgreSQL's default, `PUBLIC`).
fn executors(name: &str) -> &'static [&'static str] {
    match name {
        "calling_device" | "require_own" => &[],
        n if n.starts_with("push_") => &[DEVICE_GROUP],
        _ => &["PUBLIC"],
    }
}

/// Every table's policy letting a therapist read all its rows.
const fn therapist_reads(table: &'static str) -> Policy {
    (
        table,
        "therapist_reads",
        "SELECT",
        "nurse_therapist",
        Some("true"),
        None,
    )
}

/// Every policy of this build's schema.
fn expected_policies() -> Vec<Policy> {
    POLICIES
        .into_iter()
        .chain(TABLES.map(therapist_reads))
        .collect()
}

fn collapse(text: &str) -> String {
    text.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// Refuses a clinic database whose row-level security, policies or device privileges are not
/// this build's schema's (call it after [`super::schema::require_current`]).
///
/// # Errors
/// [`ClinicError::Unsafe`] naming the first table, policy or privilege that differs and what
/// the administrator should do; a database error.
pub fn check(client: &mut Client) -> Result<(), ClinicError> {
    let fail = |e: postgres::Error| ClinicError::database("checking row-level security", &e);
    let mut tx = client
        .build_transaction()
        .read_only(true)
        .start()
        .map_err(fail)?;
    tx.batch_execute("SET LOCAL search_path = pg_catalog")
        .map_err(fail)?;
    let unsafe_ = |what: String| {
        Err(ClinicError::Unsafe(format!(
            "the clinic database is not safe to use: {what}; nothing was read or written: the \
             clinic's administrator must restore it (nurse-ctl clinic init cannot: see \
             docs/clinic.md, \"Roles and row-level security\")"
        )))
    };
    let tables = tx
        .query(
            "SELECT c.relname::text, c.relrowsecurity
             FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace
             WHERE n.nspname = $1 AND c.relkind IN ('r', 'p') AND c.relname <> 'schema_history'",
            &[&super::SCHEMA],
        )
        .map_err(fail)?;
    for table in TABLES {
        match tables.iter().find(|r| r.get::<_, String>(0) == table) {
            None => return unsafe_(format!("the table clinic.{table} is missing")),
            Some(r) if !r.get::<_, bool>(1) => {
                return unsafe_(format!("row-level security is off on clinic.{table}"));
            }
            Some(_) => {}
        }
    }
    if let Some(r) = tables
        .iter()
        .find(|r| !TABLES.contains(&r.get::<_, String>(0).as_str()) && !r.get::<_, bool>(1))
    {
        return unsafe_(format!(
            "the table clinic.{} is not this schema's and has no row-level security",
            r.get::<_, String>(0)
        ));
    }
    let policies = tx
        .query(
            "SELECT tablename::text, policyname::text, permissive, cmd, roles::text[], qual,
                    with_check
             FROM pg_policies WHERE schemaname = $1 ORDER BY 1, 2",
            &[&super::SCHEMA],
        )
        .map_err(fail)?;
    let expected = expected_policies();
    for &(table, name, cmd, role, using, check) in &expected {
        let found = policies
            .iter()
            .find(|r| r.get::<_, String>(0) == table && r.get::<_, String>(1) == name);
        let Some(r) = found else {
            return unsafe_(format!("the policy {name} on clinic.{table} is missing"));
        };
        let same = r.get::<_, String>(2) == "PERMISSIVE"
            && r.get::<_, String>(3) == cmd
            && r.get::<_, Vec<String>>(4) == [role]
            && r.get::<_, Option<String>>(5).map(|t| collapse(&t)) == using.map(collapse)
            && r.get::<_, Option<String>>(6).map(|t| collapse(&t)) == check.map(collapse);
        if !same {
            return unsafe_(format!(
                "the policy {name} on clinic.{table} was changed (it is not the schema's)"
            ));
        }
    }
    if let Some(r) = policies.iter().find(|r| {
        let (table, name): (String, String) = (r.get(0), r.get(1));
        !expected.iter().any(|p| p.0 == table && p.1 == name)
    }) {
        return unsafe_(format!(
            "the policy {} on clinic.{} is not the schema's",
            r.get::<_, String>(1),
            r.get::<_, String>(0)
        ));
    }
    // The functions the policies are keyed on and the devices write through, as the
    // migrations made them (text, SECURITY DEFINER, pinned search path, owned by the schema's
    // owner, run by whom they say), and no other (one running as the owner could read any
    // row; one whose search path is not pinned runs what a caller's schema puts first).
    let installed = tx
        .query(
            "SELECT p.proname::text, p.prosrc, p.prosecdef, p.proconfig,
                    p.proowner = n.nspowner,
                    ARRAY(SELECT CASE WHEN a.grantee = 0 THEN 'PUBLIC'
                                      ELSE pg_get_userbyid(a.grantee)::text END
                          FROM aclexplode(coalesce(p.proacl, acldefault('f', p.proowner))) a
                          WHERE a.privilege_type = 'EXECUTE' AND a.grantee <> p.proowner
                          ORDER BY 1)
             FROM pg_proc p JOIN pg_namespace n ON n.oid = p.pronamespace
             WHERE n.nspname = $1 ORDER BY 1",
            &[&super::SCHEMA],
        )
        .map_err(fail)?;
    let known = functions();
    for r in &installed {
        let name: String = r.get(0);
        let Some(f) = known.iter().find(|f| f.name == name) else {
            return unsafe_(format!("the function clinic.{name} is not the schema's"));
        };
        let config: Option<Vec<String>> = r.get(3);
        if collapse(&f.body) != collapse(&r.get::<_, String>(1))
            || f.definer != r.get::<_, bool>(2)
            || config.map(|c| c.iter().map(|s| collapse(s)).collect()) != f.config
        {
            return unsafe_(format!(
                "the function clinic.{name} was changed (it is not the schema's)"
            ));
        }
        if !r.get::<_, bool>(4) {
            return unsafe_(format!(
                "the function clinic.{name} is not owned by the schema's owner"
            ));
        }
        if r.get::<_, Vec<String>>(5) != executors(&name) {
            return unsafe_(format!(
                "who may run the function clinic.{name} was changed (it is not the schema's: {})",
                executors(&name).join(", ")
            ));
        }
    }
    if let Some(f) = known
        .iter()
        .find(|f| !installed.iter().any(|r| r.get::<_, String>(0) == f.name))
    {
        return unsafe_(format!("the function clinic.{} is missing", f.name));
    }
    // The migrations make no view: one (running as its owner, the administrator, unless
    // security_invoker) would show any row to whoever may read it.
    if let Some(view) = tx
        .query_opt(
            "SELECT c.relname::text FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace
             WHERE n.nspname = $1 AND c.relkind IN ('v', 'm') ORDER BY 1 LIMIT 1",
            &[&super::SCHEMA],
        )
        .map_err(fail)?
    {
        return unsafe_(format!(
            "the view clinic.{} is not the schema's",
            view.get::<_, String>(0)
        ));
    }
    // The devices' group, each device's role and PUBLIC: no write privilege on any table.
    // The members of the group are the devices' roles, but for the schema's owner (the
    // administrator, who owns every table): from PostgreSQL 16 on, a CREATEROLE role is made a
    // member of each role it creates, so of nurse_device too. And from 16 on a membership
    // that neither inherits nor may SET ROLE gives none of the group's rights (the creator's
    // automatic one, by default); before 16 every membership may SET ROLE.
    let version: i32 = tx
        .query_one("SELECT current_setting('server_version_num')::int", &[])
        .map_err(fail)?
        .get(0);
    let gives_rights = if version >= 160_000 {
        "AND (m.inherit_option OR m.set_option)"
    } else {
        ""
    };
    // From 17 on, MAINTAIN (VACUUM, ANALYZE, ... and LOCK TABLE) is a table privilege too.
    let (writes, public_writes) = if version >= 170_000 {
        (
            "INSERT, UPDATE, DELETE, TRUNCATE, MAINTAIN",
            "'INSERT', 'UPDATE', 'DELETE', 'TRUNCATE', 'MAINTAIN'",
        )
    } else {
        (
            "INSERT, UPDATE, DELETE, TRUNCATE",
            "'INSERT', 'UPDATE', 'DELETE', 'TRUNCATE'",
        )
    };
    let devices = format!(
        "SELECT oid, rolname FROM pg_roles WHERE rolname = $2
         UNION ALL
         SELECT r.oid, r.rolname FROM pg_auth_members m
             JOIN pg_roles r ON r.oid = m.member
             JOIN pg_roles grp ON grp.oid = m.roleid AND grp.rolname = $2
         WHERE r.oid <> (SELECT nspowner FROM pg_namespace WHERE nspname = $1)
             {gives_rights}"
    );
    // No device has a therapist's rights (it would read every device's rows).
    if let Some(r) = tx
        .query_opt(
            &format!(
                "SELECT d.rolname::text FROM ({devices}) d
                 WHERE EXISTS (SELECT 1 FROM pg_roles WHERE rolname = $3)
                   AND pg_has_role(d.oid, $3, 'USAGE')
                 LIMIT 1"
            ),
            &[&super::SCHEMA, &DEVICE_GROUP, &THERAPIST_GROUP],
        )
        .map_err(fail)?
    {
        let role: String = r.get(0);
        let who = if role == DEVICE_GROUP {
            role
        } else {
            format!("the device role {role}")
        };
        return unsafe_(format!(
            "{who} has the rights of {THERAPIST_GROUP} (it would read every device's rows)"
        ));
    }
    let writer: Option<(String, String)> = tx
        .query_opt(
            &format!(
                "SELECT CASE WHEN g.oid = 0 THEN 'PUBLIC' ELSE g.rolname::text END, c.relname::text
             FROM pg_class c JOIN pg_namespace n ON n.oid = c.relnamespace
             CROSS JOIN ({devices} UNION ALL SELECT 0, 'PUBLIC') g
             WHERE n.nspname = $1 AND c.relkind IN ('r', 'p')
               AND CASE WHEN g.oid = 0
                   THEN EXISTS (SELECT 1 FROM aclexplode(coalesce(c.relacl, acldefault('r', c.relowner))) a
                                WHERE a.grantee = 0
                                  AND a.privilege_type IN ({public_writes}))
                   ELSE has_table_privilege(g.oid, c.oid, '{writes}')
               END
             LIMIT 1"
            ),
            &[&super::SCHEMA, &DEVICE_GROUP],
        )
        .map_err(fail)?
        .map(|r| (r.get(0), r.get(1)));
    if let Some((role, table)) = writer {
        let who = if role == DEVICE_GROUP || role == "PUBLIC" {
            role
        } else {
            format!("the device role {role}")
        };
        return unsafe_(format!(
            "{who} may write clinic.{table} directly (devices write through the schema's \
             functions only)"
        ));
    }
    tx.commit().map_err(fail)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_migrations_functions_are_read_from_their_text() {
        let found = functions();
        let names: Vec<&str> = found.iter().map(|f| f.name.as_str()).collect();
        for name in [
            "current_device",
            "finite",
            "calling_device",
            "require_own",
            "push_patient",
            "push_session",
            "push_session_v5",
            "push_repetition",
            "push_log",
        ] {
            assert!(names.contains(&name), "{name} in {names:?}");
        }
        let function = |name: &str| found.iter().find(|f| f.name == name).unwrap();
        assert!(function("push_session").definer && function("calling_device").definer);
        assert!(!function("current_device").definer && !function("finite").definer);
        assert_eq!(
            function("push_log").config,
            Some(vec!["search_path=pg_catalog, pg_temp".to_owned()])
        );
        assert_eq!(function("current_device").config, None);
        assert_eq!(
            collapse(&function("current_device").body),
            "SELECT id FROM clinic.devices WHERE role_name = current_user AND revoked_at IS NULL"
        );
    }
}
