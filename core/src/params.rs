//! Every numeric parameter of the model in one place, with the paper's default, its valid
//! range and the equation or section it comes from (S0 Table S1 is referenced by the paper but
//! not printed; the defaults here are the values the text states, and where the text gives a
//! range, its midpoint or the value it calls the reference implementation's).
//!
//! Parameters load from TOML. An unknown key, a value outside its range, or a NaN fails with a
//! [`ParamError`] that names the key and the allowed range. Choices this crate made where the
//! paper is ambiguous are listed in `docs/spec-notes.md`; each has a parameter here so a user
//! can take the other reading.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Why a parameter set was rejected.
#[derive(Debug, Error, PartialEq)]
pub enum ParamError {
    /// The TOML could not be parsed, or had an unknown key or a wrongly typed value.
    #[error("{source_name}: {message}")]
    Parse {
        /// The file (or other source) the text came from.
        source_name: String,
        /// toml's message, which names the line and the key.
        message: String,
    },
    /// A value lies outside its allowed range, or is not finite.
    #[error("parameter `{key}` = {value} is outside its allowed range [{min}, {max}] ({source_ref})")]
    OutOfRange {
        /// The parameter's key.
        key: &'static str,
        /// The value supplied.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// Where in the paper the parameter comes from.
        source_ref: &'static str,
    },
    /// Two parameters are individually valid but contradict each other.
    #[error("parameters `{a}` and `{b}` are inconsistent: {why}")]
    Inconsistent {
        /// First key.
        a: &'static str,
        /// Second key.
        b: &'static str,
        /// What is wrong.
        why: &'static str,
    },
}

/// Which form of the Autonomic Stress coupling to use (S0 Eq. 3 versus Eq. 29; see
/// `docs/spec-notes.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StressCoupling {
    /// S0 Eq. 3: the maximum over drives of w_i · ES_i, plus the recall term.
    Max,
    /// S0 Eq. 29: the clipped weighted sum of w_i · ES_i over drives, plus the recall term.
    WeightedSum,
}

/// Which Satiation Emotion the Social Bonding drive produces (S0 Eq. 7 versus S1.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BondingSatiation {
    /// S0 Eq. 7: the rate of recovery normalised by the maximum rate (the canonical form).
    Rate,
    /// S1.5: SE_SB = 1 − ES_SB while in the satiation regime.
    Complement,
}

/// Which association RBP credits for a cycle whose action came from a recalled association
/// that is not the cycle's stored snapshot (S4 Plane 4 (i) against S0 Eq. 17; spec-notes §22).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RbpExecutedCredit {
    /// S0 Eq. 17 read strictly: only the stored (or merged) snapshot is in the buffer.
    None,
    /// The executed association too, when it is an FM seed: S4 (i) confirms a seed that is
    /// acted on and followed by satiation "through standard RBP".
    Seeds,
    /// The executed association too, whatever its origin.
    All,
}

macro_rules! numeric_params {
    ($( $(#[doc = $doc:literal])* $name:ident : $ty:ty = $default:expr, [$min:expr, $max:expr], $src:literal; )*) => {
        /// All parameters of the XMMM logic loop (see the module docs).
        #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
        #[serde(default, deny_unknown_fields)]
        pub struct Params {
            $( $(#[doc = $doc])* pub $name: $ty, )*
            /// Which Autonomic Stress coupling equation to use (S0 Eq. 3 or Eq. 29).
            pub stress_coupling: StressCoupling,
            /// Which Satiation Emotion the Social Bonding drive produces (S0 Eq. 7 or S1.5).
            pub bonding_satiation: BondingSatiation,
            /// Threading enabled (false reproduces the S1 §5.5 lesion).
            pub threading_enabled: bool,
            /// Clamp Focus to this value instead of |D_PD| (S1 §6.4 focus-clamp study).
            pub focus_clamp: Option<f32>,
            /// RBP credits only buffered snapshots stored under the satiated drive (spec-notes).
            pub rbp_prime_drive_only: bool,
            /// Whether RBP also credits the association a cycle's action came from, when it is
            /// not that cycle's snapshot (S4 (i); spec-notes §22).
            pub rbp_credit_executed: RbpExecutedCredit,
            /// RBP also runs on satiation events of Autonomic Stress (S0 M10.2 secondary
            /// reinforcement through the buffer; spec-notes).
            pub secondary_reinforcement: bool,
        }

        impl Default for Params {
            fn default() -> Self {
                Self {
                    $( $name: $default, )*
                    stress_coupling: StressCoupling::Max,
                    bonding_satiation: BondingSatiation::Rate,
                    threading_enabled: true,
                    focus_clamp: None,
                    rbp_prime_drive_only: true,
                    rbp_credit_executed: RbpExecutedCredit::Seeds,
                    secondary_reinforcement: false,
                }
            }
        }

        /// One row of the parameter table: key, default, range and source.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct ParamInfo {
            /// The TOML key.
            pub key: &'static str,
            /// The default value.
            pub default: f64,
            /// Smallest allowed value.
            pub min: f64,
            /// Largest allowed value.
            pub max: f64,
            /// The equation or section of the paper.
            pub source_ref: &'static str,
            /// The doc line.
            pub doc: &'static str,
        }

        impl Params {
            /// The table of every numeric parameter with its default, range and source.
            pub fn table() -> Vec<ParamInfo> {
                let d = Params::default();
                vec![$( ParamInfo {
                    key: stringify!($name),
                    default: d.$name as f64,
                    min: $min as f64,
                    max: $max as f64,
                    source_ref: $src,
                    doc: concat!($($doc),*),
                }, )*]
            }

            /// Check every value against its range; NaN and infinity are out of range.
            pub fn validate(&self) -> Result<(), ParamError> {
                $(
                    let v = self.$name as f64;
                    if !v.is_finite() || v < ($min as f64) || v > ($max as f64) {
                        return Err(ParamError::OutOfRange {
                            key: stringify!($name), value: v,
                            min: $min as f64, max: $max as f64, source_ref: $src,
                        });
                    }
                )*
                if let Some(f) = self.focus_clamp {
                    if !f.is_finite() || !(0.0..=1.0).contains(&f) {
                        return Err(ParamError::OutOfRange {
                            key: "focus_clamp", value: f as f64, min: 0.0, max: 1.0,
                            source_ref: "S1 §6.4",
                        });
                    }
                }
                if self.if_init >= self.if_retrieval_floor {
                    return Err(ParamError::Inconsistent {
                        a: "if_init", b: "if_retrieval_floor",
                        why: "a new association would be a retrieval candidate before any reinforcement; if_init must be below if_retrieval_floor",
                    });
                }
                Ok(())
            }
        }
    };
}

numeric_params! {
    /// Seconds of simulated time per logic-loop cycle.
    cycle_seconds: f32 = 0.1, [0.001, 10.0], "S0 M1: ≈ 10 Hz";
    /// α of Eq. 14, the running-average learning rate of the Impact Factor.
    alpha: f32 = 0.9, [0.0, 0.999], "S0 Eq. 14: 0.85–0.95";
    /// β of Eq. 15, the passive decay factor applied once per decay period.
    beta: f32 = 0.98, [0.5, 1.0], "S0 Eq. 15: 0.97–0.99";
    /// Cycles per application of Eq. 15 (the paper is silent; see spec-notes).
    decay_period_cycles: u32 = 600, [1, 1_000_000], "S0 Eq. 15 (period: spec-notes)";
    /// Impact Factor of a newly stored association.
    if_init: f32 = 0.01, [0.0, 1.0], "S0 M5, step 8: IF_init";
    /// Associations below this IF are stored experience, not action candidates (spec-notes).
    if_retrieval_floor: f32 = 0.05, [0.0, 1.0], "S0 Eq. 16 (floor: spec-notes)";
    /// Default Correlation Sensitivity of a new association.
    cs_default: f32 = 0.10, [0.0, 0.99], "S0 M5.4-i: 0.10";
    /// γ+: CS tightening after a successful partial match.
    cs_tighten: f32 = 0.05, [0.0, 0.5], "S0 M5.4 tightening rule: 0.05";
    /// γ−: CS relaxation after a failed partial match.
    cs_relax: f32 = 0.02, [0.0, 0.5], "S0 M5.4 relaxation rule: 0.02";
    /// Largest CS an association can reach by tightening.
    cs_max: f32 = 0.95, [0.0, 0.99], "S0 M5.4 (cap: spec-notes)";
    /// α_c, the drive-pressure global CS floor: CS_eff = CS·(1 − α_c·|DE_PD|).
    alpha_c: f32 = 0.5, [0.0, 1.0], "S0 M5.4 drive-pressure modulation: ≈ 0.5";
    /// Similarity at or above which a match is exact and executed without threading.
    cs_exact: f32 = 0.90, [0.0, 1.0], "S0 M8.3 mode 4: CS ≥ 0.90";
    /// Weight λ_S of the sensory part of the anchor-state similarity (the drive part has 1 − λ_S).
    sensory_weight: f32 = 0.7, [0.0, 1.0], "S0 M5.3 compound anchor state (weight: spec-notes)";
    /// Weight of the proprioceptive channels (wheel speeds, heading) in the sensory part of an
    /// anchor, before it is normalised; 1 takes the percept as delivered (spec-notes).
    proprioceptive_weight: f32 = 1.0, [0.0, 1.0], "S0 M5.3 compound anchor state (channel weights: spec-notes)";
    /// Similarity above which a new snapshot updates an existing association instead of
    /// being stored anew (same action and prime drive).
    merge_similarity: f32 = 0.98, [0.5, 1.0], "S0 M5: stored or used to update";
    /// Sensory similarity at or above which an association counts as S-matched (gut feel).
    s_match_threshold: f32 = 0.6, [0.0, 1.0], "S0 M5.3 non-contextual recall; S3.3";
    /// Gain of the recalled (gut-feel) term in the Autonomic Stress error signal.
    stress_recall_gain: f32 = 1.0, [0.0, 10.0], "S0 Eq. 3/29 second term";
    /// Default coupling weight w_i of a drive onto Autonomic Stress.
    stress_weight: f32 = 0.4, [0.0, 1.0], "S0 Eq. 3/29 w_i";
    /// Reference stress level at which θ_act is unmodulated.
    stress_reference: f32 = 0.25, [0.0, 1.0], "S0 M8.3 θ_act modulation (spec-notes)";
    /// Gain of the net-stress modulation of θ_act: θ_eff = θ_act·(1 + g·(ref − ES_AS)).
    theta_act_stress_gain: f32 = 0.5, [0.0, 4.0], "S0 M8.3 θ_act modulation (spec-notes)";
    /// θ_act, the directed-threading activation threshold.
    theta_act: f32 = 0.10, [0.0, 1.0], "S0 Eq. 27, 36; Methods B: 0.10";
    /// K_TB, depth of the temporal buffer.
    k_tb: u32 = 5, [1, 64], "S0 Eq. 17: 3–5";
    /// γ, temporal discount of RBP.
    gamma: f32 = 0.9, [0.0, 1.0], "S0 Eq. 18: 0.85–0.95";
    /// K_TC, depth of the Threading Cache.
    k_tc: u32 = 10, [1, 20], "S0 Eq. 35–36: 10, at most 20";
    /// Cycles an executed learned candidate may take to produce BSOR+ or satiation before
    /// the ECB advances to the next candidate.
    ecb_patience: u32 = 5, [1, 1000], "S0 M5.5 TC/ECB (window: K_TB)";
    /// η, the ΔAS prediction average.
    eta: f32 = 0.9, [0.0, 0.999], "S0 Eq. 20: ≈ 0.90";
    /// θ_BSOR, activation threshold of the prediction error.
    theta_bsor: f32 = 0.05, [0.0, 1.0], "S0 Eq. 22";
    /// δ_max, prediction error giving full BSOR.
    delta_max: f32 = 0.5, [0.001, 2.0], "S0 Eq. 22";
    /// κ+, BSOR+ gain.
    kappa_plus: f32 = 0.6, [0.0, 1.0], "S0 Eq. 23: 0.6";
    /// κ−, BSOR− gain.
    kappa_minus: f32 = 0.6, [0.0, 1.0], "S0 Eq. 24: 0.6";
    /// τ_BSOR, cycles the enhanced emotions persist after activation.
    tau_bsor: u32 = 4, [0, 100], "S0 M7.2: 3–5";
    /// Score IF·sim at which a learned association overrides a learn-modifiable reflex.
    reflex_override_score: f32 = 0.3, [0.0, 1.0], "S0 M4 learn-modifiable reflexes";
    /// Score IF·sim below which a learned candidate does not pre-empt the tutor (S1 §5.1: the
    /// tutor guides when no learned association applies; spec-notes).
    tutor_yield_score: f32 = 0.15, [0.0, 1.0], "S1 §5.1 tutor; S0 M9 (threshold: spec-notes)";
    /// Sensory similarity at which a phobia association is recognised.
    phobia_threshold: f32 = 0.8, [0.0, 1.0], "S0 M9 phobia trigger; S1 §5.3";
    /// Smallest SE at which a satiation event (Eq. 28) counts: "+0.01 represents the slowest
    /// perceptible improvement" (S0 M3.2); below it, jitter of a recall-driven ES is not a reward.
    satiation_min_se: f32 = 0.05, [0.0, 1.0], "S0 Eq. 28, M3.2 (threshold: spec-notes)";
    /// Smallest SE (as a fraction of ES_dot_max) of a fall of ES that puts a drive in the
    /// satiation regime of Eq. 8 and counts for Eq. 28; 0 reads "dES/dt < 0" literally.
    satiation_perceptible_se: f32 = 0.0, [0.0, 1.0], "S0 M3.2: +0.01 the slowest perceptible improvement (spec-notes)";
    /// Smallest SE of an Autonomic Stress satiation event that triggers secondary RBP (when
    /// `secondary_reinforcement` is on): relief from recognising a cue, not recall flicker.
    secondary_min_se: f32 = 0.15, [0.0, 1.0], "S0 M10.2 (threshold: spec-notes)";
    /// Cycles an exploratory action persists before a new one is drawn.
    exploration_persistence: u32 = 5, [1, 1000], "S1 §5.1 exploration (spec-notes)";
}

impl Params {
    /// Parse parameters from TOML text; `source_name` names the file in errors.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, ParamError> {
        let params: Params = toml::from_str(text).map_err(|e| ParamError::Parse {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// The parameters as TOML text (every key, so a run directory states what it used).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("Params serialise to TOML")
    }
}

/// One `KEY=VALUE` assignment to a parameter, as `--set` takes it on the command line: the
/// key is checked against [`Params`]'s fields when it is parsed, the value's type and range
/// when it is applied ([`Params::with_settings`]). The value is TOML (`0.3`, `true`, `5`); a
/// bare word is taken as a string (`stress_coupling=weighted_sum`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamSetting {
    key: String,
    value: toml::Value,
}

impl ParamSetting {
    /// Every key a setting may name (the numeric table, then the choices and switches).
    pub fn keys() -> Vec<String> {
        let with_every_key = Params {
            focus_clamp: Some(0.0),
            ..Params::default()
        };
        let table = toml::Table::try_from(&with_every_key).expect("Params serialise to a TOML table");
        table.keys().cloned().collect()
    }
}

impl std::fmt::Display for ParamSetting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} = {}", self.key, self.value)
    }
}

impl std::str::FromStr for ParamSetting {
    type Err = ParamError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let err = |message: String| ParamError::Parse {
            source_name: text.to_string(),
            message,
        };
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| err("expected KEY=VALUE (see `xmmm params` for the keys)".into()))?;
        let (key, value) = (key.trim(), value.trim());
        let keys = Self::keys();
        if !keys.iter().any(|k| k == key) {
            return Err(err(format!(
                "unknown parameter `{key}`; the parameters are {}",
                keys.join(", ")
            )));
        }
        if value.is_empty() {
            return Err(err(format!("no value for `{key}`")));
        }
        let value = match toml::from_str::<toml::Table>(&format!("v = {value}")) {
            Ok(mut t) => t.remove("v").expect("the table has the key it was parsed with"),
            Err(_) => toml::Value::String(value.to_string()),
        };
        Ok(Self {
            key: key.to_string(),
            value,
        })
    }
}

impl Params {
    /// These parameters with `settings` applied in order, checked as a file would be (the
    /// value's type, its range, and the consistency rules).
    pub fn with_settings(&self, settings: &[ParamSetting]) -> Result<Params, ParamError> {
        if settings.is_empty() {
            return Ok(self.clone());
        }
        let mut table = toml::Table::try_from(self).expect("Params serialise to a TOML table");
        for s in settings {
            table.insert(s.key.clone(), s.value.clone());
        }
        let named: Vec<String> = settings.iter().map(ToString::to_string).collect();
        let params: Params = table.try_into().map_err(|e: toml::de::Error| ParamError::Parse {
            source_name: named.join(", "),
            message: e.message().to_string(),
        })?;
        params.validate()?;
        Ok(params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_round_trip() {
        let p = Params::default();
        p.validate().unwrap();
        let text = p.to_toml_string();
        assert_eq!(Params::from_toml_str(&text, "t").unwrap(), p);
    }

    #[test]
    fn unknown_key_names_the_key_and_line() {
        let err = Params::from_toml_str("alpha = 0.9\nalphaa = 0.3\n", "p.toml").unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains("p.toml"), "{msg}");
        assert!(msg.contains("alphaa"), "{msg}");
        assert!(msg.contains("line 2"), "{msg}");
    }

    #[test]
    fn out_of_range_and_nan_name_key_and_range() {
        let err = Params::from_toml_str("gamma = 1.5\n", "p.toml").unwrap_err();
        assert_eq!(
            err.to_string(),
            "parameter `gamma` = 1.5 is outside its allowed range [0, 1] (S0 Eq. 18: 0.85–0.95)"
        );
        let err = Params::from_toml_str("eta = nan\n", "p.toml").unwrap_err();
        assert!(matches!(err, ParamError::OutOfRange { key: "eta", .. }), "{err}");
        let err = Params::from_toml_str("k_tc = 21\n", "p.toml").unwrap_err();
        assert!(matches!(err, ParamError::OutOfRange { key: "k_tc", .. }), "{err}");
    }

    #[test]
    fn inconsistent_if_floor_is_rejected() {
        let err = Params::from_toml_str("if_init = 0.2\n", "p.toml").unwrap_err();
        assert!(matches!(err, ParamError::Inconsistent { .. }), "{err}");
    }

    #[test]
    fn table_lists_every_numeric_parameter_with_a_source() {
        let t = Params::table();
        assert!(t.len() >= 30);
        assert!(
            t.iter()
                .all(|r| !r.source_ref.is_empty() && r.min <= r.default && r.default <= r.max)
        );
    }

    fn set(text: &str) -> Result<Params, ParamError> {
        let s: ParamSetting = text.parse()?;
        Params::default().with_settings(&[s])
    }

    #[test]
    fn a_setting_changes_only_its_key() {
        let p = set("cs_default=0.3").unwrap();
        assert_eq!(
            p,
            Params {
                cs_default: 0.3,
                ..Params::default()
            }
        );
        assert_eq!(set("k_tb = 3").unwrap().k_tb, 3);
        assert!(set("secondary_reinforcement=true").unwrap().secondary_reinforcement);
        assert_eq!(set("focus_clamp=0.5").unwrap().focus_clamp, Some(0.5));
        assert_eq!(
            set("stress_coupling=weighted_sum").unwrap().stress_coupling,
            StressCoupling::WeightedSum
        );
        let two: Vec<ParamSetting> = vec!["gamma=0.85".parse().unwrap(), "gamma=0.95".parse().unwrap()];
        assert_eq!(
            Params::default().with_settings(&two).unwrap().gamma,
            0.95,
            "applied in order"
        );
    }

    #[test]
    fn a_bad_setting_names_the_key_and_what_is_allowed() {
        let e = "cs_defualt=0.3".parse::<ParamSetting>().unwrap_err().to_string();
        assert!(
            e.starts_with("cs_defualt=0.3: ") && e.contains("unknown parameter `cs_defualt`"),
            "{e}"
        );
        assert!(
            e.contains("cs_default") && e.contains("secondary_reinforcement"),
            "lists the keys: {e}"
        );
        let e = "cs_default".parse::<ParamSetting>().unwrap_err().to_string();
        assert!(e.contains("expected KEY=VALUE"), "{e}");
        let e = "cs_default=".parse::<ParamSetting>().unwrap_err().to_string();
        assert!(e.contains("no value"), "{e}");
        let e = set("gamma=1.5").unwrap_err().to_string();
        assert!(e.contains("`gamma` = 1.5") && e.contains("[0, 1]"), "{e}");
        let e = set("k_tb=many").unwrap_err().to_string();
        assert!(e.starts_with("k_tb = \"many\": ") && e.contains("u32"), "{e}");
        assert!(matches!(set("if_init=0.2"), Err(ParamError::Inconsistent { .. })));
    }
}
