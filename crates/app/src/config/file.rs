//! The configuration file's format: its sections and keys, as serde reads and writes them.
//! Every key is optional on reading (what is left out keeps the prototype's value, to the last
//! bit); [`ConfigFile::of`] writes every key of a configuration back, which is the log's
//! metadata and the list of keys the property tests try.

use std::collections::BTreeMap;

use nurse_kinematics::Side;
use serde::{Deserialize, Serialize};

use nurse_picservo::codec::PathRate;

use super::Config;
use crate::run::Motion;

/// The file.
#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ConfigFile {
    #[serde(default)]
    pub(super) geometry: GeometrySection,
    #[serde(default)]
    pub(super) gains: GainsSection,
    #[serde(default)]
    pub(super) limits: LimitsSection,
    #[serde(default)]
    pub(super) device: DeviceSection,
    #[serde(default)]
    pub(super) varone: VaroneSection,
    #[serde(default)]
    pub(super) clinic: ClinicSection,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct VaroneSection {
    pub(super) pronosupination_level: Option<i64>,
    pub(super) deviation_level: Option<i64>,
    pub(super) flexion_level: Option<i64>,
    pub(super) cutoff_hz: Option<f64>,
    pub(super) required: Option<bool>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ClinicSection {
    /// Never written back: it holds the device's password.
    #[serde(skip_serializing)]
    pub(super) url: Option<String>,
    pub(super) log_limit_mib: Option<u32>,
    pub(super) auto_sync: Option<bool>,
    pub(super) ca_file: Option<std::path::PathBuf>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GeometrySection {
    pub(super) h_mm: Option<f64>,
    pub(super) l5_mm: Option<f64>,
    pub(super) l6_mm: Option<f64>,
    pub(super) ab_mm: Option<f64>,
    pub(super) l7_mm: Option<f64>,
    pub(super) l8_mm: Option<f64>,
    pub(super) l9_mm: Option<f64>,
    pub(super) joint_min_deg: Option<f64>,
    pub(super) joint_max_deg: Option<f64>,
    pub(super) pantograph_side: Option<SideName>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GainsSection {
    pub(super) kp: Option<u16>,
    pub(super) kd: Option<u16>,
    pub(super) ki: Option<u16>,
    pub(super) il: Option<u16>,
    pub(super) ol: Option<u8>,
    pub(super) cl: Option<u8>,
    pub(super) el: Option<u16>,
    pub(super) sr: Option<u8>,
    pub(super) db: Option<u8>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LimitsSection {
    pub(super) joint_margin_deg: Option<f64>,
    pub(super) max_rate_deg_s: Option<f64>,
    pub(super) max_accel_deg_s2: Option<f64>,
    pub(super) max_following_error_deg: Option<f64>,
    pub(super) max_current_a: Option<f64>,
    pub(super) status_timeout_ms: Option<f64>,
    pub(super) assist_force_n: Option<f64>,
}

#[derive(Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DeviceSection {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(super) port: Option<String>,
    pub(super) cycle_ms: Option<f64>,
    pub(super) home_theta1_deg: Option<f64>,
    pub(super) home_theta2_deg: Option<f64>,
    pub(super) counts_per_rev: Option<u32>,
    pub(super) amps_per_adc_count: Option<f64>,
    pub(super) torque_nmm_per_a: Option<f64>,
    pub(super) approach_speed_mm_s: Option<f64>,
    pub(super) motion: Option<MotionName>,
    pub(super) path_rate_hz: Option<u32>,
    pub(super) path_horizon_ms: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum MotionName {
    Stream,
    Path,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub(super) enum SideName {
    Left,
    Right,
}

impl ConfigFile {
    /// The file that gives `config`, every key set.
    pub(super) fn of(config: &Config) -> Self {
        let p = config.geometry.params();
        let g = config.run.gains.gains;
        let l = &config.run.limits;
        let r = &config.run;
        Self {
            geometry: GeometrySection {
                h_mm: Some(p.h_mm),
                l5_mm: Some(p.l5_mm),
                l6_mm: Some(p.l6_mm),
                ab_mm: Some(p.ab_mm),
                l7_mm: Some(p.l7_mm),
                l8_mm: Some(p.l8_mm),
                l9_mm: Some(p.l9_mm),
                joint_min_deg: Some(p.joint_min_rad.to_degrees()),
                joint_max_deg: Some(p.joint_max_rad.to_degrees()),
                pantograph_side: Some(match p.pantograph_side {
                    Side::Left => SideName::Left,
                    Side::Right => SideName::Right,
                }),
            },
            gains: GainsSection {
                kp: Some(g.kp),
                kd: Some(g.kd),
                ki: Some(g.ki),
                il: Some(g.integration_limit),
                ol: Some(g.output_limit),
                cl: Some(g.current_limit),
                el: Some(g.position_error_limit_counts),
                sr: Some(g.derivative_lookback_ticks),
                db: Some(g.deadband),
            },
            limits: LimitsSection {
                joint_margin_deg: Some(l.joint_margin_rad.to_degrees()),
                max_rate_deg_s: Some(l.max_rate_rad_s.to_degrees()),
                max_accel_deg_s2: Some(l.max_accel_rad_s2.to_degrees()),
                max_following_error_deg: Some(l.max_following_error_rad.to_degrees()),
                max_current_a: Some(l.max_current_a),
                status_timeout_ms: Some(l.status_timeout_s * 1e3),
                assist_force_n: Some(r.assist_force_n),
            },
            device: DeviceSection {
                port: config.port.clone(),
                cycle_ms: Some(r.cycle.as_secs_f64() * 1e3),
                home_theta1_deg: Some(r.home.theta1_deg()),
                home_theta2_deg: Some(r.home.theta2_deg()),
                counts_per_rev: Some(r.counts_per_rev),
                amps_per_adc_count: Some(r.amps_per_adc_count),
                torque_nmm_per_a: Some(r.torque_nmm_per_a),
                approach_speed_mm_s: Some(r.approach_speed_mm_s),
                motion: Some(match r.motion {
                    Motion::Stream => MotionName::Stream,
                    Motion::Path => MotionName::Path,
                }),
                path_rate_hz: Some(match r.path_rate {
                    PathRate::Hz30 => 30,
                    PathRate::Hz60 => 60,
                    PathRate::Hz120 => 120,
                }),
                path_horizon_ms: Some(r.path_horizon.as_secs_f64() * 1e3),
            },
            varone: {
                let [p, d, f] = config.varone.levels.levels.map(i64::from);
                VaroneSection {
                    pronosupination_level: Some(p),
                    deviation_level: Some(d),
                    flexion_level: Some(f),
                    cutoff_hz: Some(config.varone.cutoff_hz),
                    required: Some(config.varone.required),
                }
            },
            clinic: ClinicSection {
                url: None,
                log_limit_mib: Some(config.clinic.log_limit_mib),
                auto_sync: Some(config.clinic.auto_sync),
                ca_file: config.clinic.ca_file.clone(),
            },
        }
    }

    /// Every key that is set, as `section.key` and the value as the file would hold it.
    pub(super) fn keys_and_values(&self) -> BTreeMap<String, String> {
        let table = toml::Table::try_from(self).expect("a configuration serialises");
        let mut out = BTreeMap::new();
        for (section, keys) in table {
            let Some(keys) = keys.as_table() else {
                continue;
            };
            for (key, value) in keys {
                let shown = match value {
                    toml::Value::String(s) => s.clone(),
                    toml::Value::Integer(i) => i.to_string(),
                    toml::Value::Float(f) => f.to_string(),
                    toml::Value::Boolean(b) => b.to_string(),
                    other => format!("{other:?}"),
                };
                out.insert(format!("{section}.{key}"), shown);
            }
        }
        out
    }
}
