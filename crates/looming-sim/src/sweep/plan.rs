//! A sweep's plan: the base scenario, the settings it varies, and the
//! scenario of run `i` drawn from the stream seeded by (seed, i).

use looming_core::rng::SplitMix64;
use toml::Value;

use super::SweepError;
use super::distribution::{Distribution, KINDS, written_as_integers};
use crate::scenario::{RunOverride, Scenario, Strategy};

/// Default speed above which a touchdown counts as a crash (m/s).
pub const DEFAULT_CRASH_SPEED_MPS: f64 = 0.5;
/// Default height, as a multiple of the initial one, above which the
/// vehicle is taken to have flown away (the run ends as diverged).
pub const DEFAULT_MAX_HEIGHT_FACTOR: f64 = 3.0;

/// How runs are judged (`[sweep]`'s own keys).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Judging {
    /// A touchdown faster than this is a crash (m/s, > 0).
    pub crash_speed_mps: f64,
    /// Above this multiple of its initial height the vehicle has flown
    /// away (> 1).
    pub max_height_factor: f64,
}

/// One varied setting.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Dotted path into the scenario, e.g. `vehicle.height_m`.
    pub path: String,
    /// Its distribution.
    pub distribution: Distribution,
    /// Drawn as an integer.
    pub integer: bool,
}

/// Run `i` of a sweep, ready to fly.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Run index.
    pub index: u64,
    /// The scenario of the run (one landing, its settings drawn).
    pub scenario: Scenario,
    /// The landing of the base scenario's `[[runs]]` it flies, if any.
    pub landing: Option<String>,
    /// The drawn value of each parameter, as CSV cell text (a number, a
    /// string, or `#k` for the k-th choice of a table or array).
    pub cells: Vec<String>,
}

/// A sweep: a scenario and the distributions of `[sweep.vary]`.
#[derive(Debug, Clone)]
pub struct Sweep {
    base: toml::Table,
    base_scenario: Scenario,
    landings: Vec<RunOverride>,
    parameters: Vec<Parameter>,
    /// How runs are judged.
    pub judging: Judging,
}

/// The stream seed of run `index` of a sweep seeded `seed`: SplitMix64's
/// finaliser over both, so that neighbouring runs and neighbouring seeds
/// get unrelated streams.
pub fn run_seed(seed: u64, index: u64) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    mix(mix(seed.wrapping_add(0x9E37_79B9_7F4A_7C15)) ^ index.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

fn one_line(text: &str) -> String {
    text.split('\n')
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

fn value_text(value: &Value) -> String {
    match value {
        Value::String(text) => format!("{text:?}"),
        other => other.to_string(),
    }
}

/// Sets `path` (dotted; a number indexes an array) in `table` to `value`,
/// creating missing tables on the way.
pub fn set_path(table: &mut toml::Table, path: &str, value: Value) -> Result<(), String> {
    let segments: Vec<&str> = path.split('.').collect();
    let Some((first, rest)) = segments.split_first() else {
        return Err("empty path".to_owned());
    };
    let child = table
        .entry((*first).to_owned())
        .or_insert_with(|| Value::Table(toml::Table::new()));
    set_in(child, rest, (*first).to_owned(), value)
}

fn set_in(here: &mut Value, rest: &[&str], so_far: String, value: Value) -> Result<(), String> {
    let Some((segment, tail)) = rest.split_first() else {
        *here = value;
        return Ok(());
    };
    let next = format!("{so_far}.{segment}");
    let child = match here {
        Value::Table(inner) => inner
            .entry((*segment).to_owned())
            .or_insert_with(|| Value::Table(toml::Table::new())),
        Value::Array(items) => {
            let index: usize = segment
                .parse()
                .map_err(|_| format!("`{so_far}` is an array: `{next}` needs an index"))?;
            let count = items.len();
            items.get_mut(index).ok_or_else(|| {
                format!("`{next}`: index {index} is past the array's {count} items")
            })?
        }
        _ => return Err(format!("`{so_far}` is not a table")),
    };
    set_in(child, tail, next, value)
}

/// The value at `path`, if any.
fn get_path<'a>(table: &'a toml::Table, path: &str) -> Option<&'a Value> {
    let mut segments = path.split('.');
    let mut here = table.get(segments.next()?)?;
    for segment in segments {
        here = match here {
            Value::Table(inner) => inner.get(segment)?,
            Value::Array(items) => items.get(segment.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(here)
}

/// `[sweep.vary]` flattened to (path, distribution table), in path order.
fn flatten(
    table: &toml::Table,
    prefix: &str,
    out: &mut Vec<(String, toml::Table)>,
) -> Result<(), SweepError> {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            Value::Table(inner) if KINDS.iter().any(|kind| inner.contains_key(*kind)) => {
                out.push((path, inner.clone()));
            }
            Value::Table(inner) if !inner.is_empty() => flatten(inner, &path, out)?,
            _ => {
                return Err(SweepError::Setting {
                    path,
                    message: "expected a distribution such as { uniform = [1.0, 2.0] }".to_owned(),
                });
            }
        }
    }
    Ok(())
}

fn deserialize(table: toml::Table) -> Result<Scenario, String> {
    let scenario: Scenario = Value::Table(table)
        .try_into()
        .map_err(|error: toml::de::Error| one_line(&error.to_string()))?;
    scenario.validate().map_err(|error| error.to_string())?;
    Ok(scenario)
}

impl Sweep {
    /// Reads a scenario with a `[sweep]` table (or none: then only the
    /// seeds change from run to run) and checks every distribution
    /// against the scenario: each setting must exist, and the scenario
    /// must be valid at the ends of each range and with every choice.
    pub fn from_toml(text: &str) -> Result<Self, SweepError> {
        let mut base: toml::Table = toml::from_str(text)
            .map_err(|error| SweepError::Parse(one_line(&error.to_string())))?;
        let spec = match base.remove("sweep") {
            None => toml::Table::new(),
            Some(Value::Table(spec)) => spec,
            Some(_) => return Err(SweepError::Spec("`sweep` must be a table".to_owned())),
        };
        let base_scenario = deserialize(base.clone()).map_err(SweepError::Parse)?;
        let landings = base_scenario.runs.clone();
        base.remove("runs");
        let mut base_scenario = base_scenario;
        base_scenario.runs.clear();

        let number = |key: &str, default: f64| -> Result<f64, SweepError> {
            match spec.get(key) {
                None => Ok(default),
                Some(Value::Float(x)) => Ok(*x),
                Some(Value::Integer(n)) => Ok(*n as f64),
                Some(_) => Err(SweepError::Spec(format!("`sweep.{key}` must be a number"))),
            }
        };
        let judging = Judging {
            crash_speed_mps: number("crash_speed_mps", DEFAULT_CRASH_SPEED_MPS)?,
            max_height_factor: number("max_height_factor", DEFAULT_MAX_HEIGHT_FACTOR)?,
        };
        if !(judging.crash_speed_mps.is_finite() && judging.crash_speed_mps > 0.0) {
            return Err(SweepError::Spec(format!(
                "`sweep.crash_speed_mps` = {} must be a finite number above 0",
                judging.crash_speed_mps
            )));
        }
        if !(judging.max_height_factor.is_finite() && judging.max_height_factor > 1.0) {
            return Err(SweepError::Spec(format!(
                "`sweep.max_height_factor` = {} must be a finite number above 1",
                judging.max_height_factor
            )));
        }
        if let Some(unknown) = spec
            .keys()
            .find(|key| !["crash_speed_mps", "max_height_factor", "vary"].contains(&key.as_str()))
        {
            return Err(SweepError::Spec(format!(
                "unknown key `sweep.{unknown}` (known: crash_speed_mps, max_height_factor, vary)"
            )));
        }
        let mut flat = Vec::new();
        match spec.get("vary") {
            None => {}
            Some(Value::Table(vary)) => flatten(vary, "", &mut flat)?,
            Some(_) => return Err(SweepError::Spec("`sweep.vary` must be a table".to_owned())),
        }
        let mut parameters = Vec::with_capacity(flat.len());
        for (path, table) in flat {
            let setting = |message: String| SweepError::Setting {
                path: path.clone(),
                message,
            };
            if path == "runs" || path.starts_with("runs.") || path == "name" {
                return Err(setting("cannot be varied".to_owned()));
            }
            let distribution =
                Distribution::from_table(&table).map_err(|error| setting(error.0))?;
            let integer = match get_path(&base, &path) {
                Some(Value::Integer(_)) => true,
                Some(Value::Float(_)) => false,
                None => written_as_integers(&table),
                Some(other) => {
                    if !matches!(distribution, Distribution::Choice { .. }) {
                        return Err(setting(format!(
                            "is a {} setting: only `choice` can vary it",
                            other.type_str()
                        )));
                    }
                    false
                }
            };
            for value in distribution.extremes(integer) {
                let mut probe = base.clone();
                let shown = value_text(&value);
                set_path(&mut probe, &path, value).map_err(setting)?;
                deserialize(probe)
                    .map_err(|error| setting(format!("the scenario refuses {shown}: {error}")))?;
            }
            parameters.push(Parameter {
                path,
                distribution,
                integer,
            });
        }
        Ok(Self {
            base,
            base_scenario,
            landings,
            parameters,
            judging,
        })
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.base_scenario.name
    }

    /// The base scenario (its `[[runs]]` removed).
    pub fn base_scenario(&self) -> &Scenario {
        &self.base_scenario
    }

    /// The varied settings, in path order (the order of their columns).
    pub fn parameters(&self) -> &[Parameter] {
        &self.parameters
    }

    /// Whether the runs fly the base scenario's `[[runs]]` in turn.
    pub fn has_landings(&self) -> bool {
        !self.landings.is_empty()
    }

    fn varies(&self, path: &str) -> bool {
        self.parameters.iter().any(|p| p.path == path)
    }

    /// Run `index` of the sweep seeded `seed`. Its stream first gives the
    /// seeds of the vehicle, the sensor, the IMU and the clock, then one
    /// draw per parameter in path order: adding a parameter leaves the
    /// noise of every run as it was (common random numbers). With
    /// `[[runs]]`, run `i` flies landing `i mod (number of landings)`
    /// (its height and set-point, unless varied; its seed is replaced).
    pub fn plan(&self, seed: u64, index: u64) -> Result<PlannedRun, SweepError> {
        let mut rng = SplitMix64::new(run_seed(seed, index));
        let seeds = [
            rng.next_u64(),
            rng.next_u64(),
            rng.next_u64(),
            rng.next_u64(),
        ];
        let mut cells = Vec::with_capacity(self.parameters.len());
        let mut scenario = if self.parameters.is_empty() {
            self.base_scenario.clone()
        } else {
            let mut table = self.base.clone();
            for parameter in &self.parameters {
                let (value, choice) = parameter.distribution.draw(&mut rng, parameter.integer);
                cells.push(match (&value, choice) {
                    (Value::Table(_) | Value::Array(_), Some(k)) => format!("#{k}"),
                    (Value::String(text), _) => text.clone(),
                    (other, _) => other.to_string(),
                });
                set_path(&mut table, &parameter.path, value).map_err(|message| {
                    SweepError::Setting {
                        path: parameter.path.clone(),
                        message,
                    }
                })?;
            }
            deserialize(table).map_err(|message| SweepError::Run { index, message })?
        };
        let landing = (!self.landings.is_empty())
            .then(|| &self.landings[(index % self.landings.len() as u64) as usize]);
        if let Some(run) = landing {
            if let Some(height_m) = run
                .vehicle_height_m
                .filter(|_| !self.varies("vehicle.height_m"))
            {
                scenario.vehicle.height_m = height_m;
            }
            if let Some(setpoint) = run
                .setpoint_per_s
                .filter(|_| !self.varies("strategy.setpoint_per_s"))
            {
                scenario.set_setpoint(setpoint);
            }
            scenario.name = run.name.clone();
        }
        let [vehicle, sensor, imu, timing] = seeds;
        let vehicle = if self.varies("vehicle.seed") {
            scenario.vehicle.seed
        } else {
            vehicle
        };
        let sensor = if self.varies("sensor.seed") {
            scenario.sensor_seed()
        } else {
            sensor
        };
        let imu = if self.varies("sensor.imu.seed") {
            scenario.imu_seed().unwrap_or(imu)
        } else {
            imu
        };
        scenario.set_seeds(vehicle, sensor, imu);
        if !self.varies("timing.seed") {
            scenario.timing.seed = timing;
        }
        if landing.is_some() {
            scenario.validate().map_err(|error| SweepError::Run {
                index,
                message: error.to_string(),
            })?;
        }
        Ok(PlannedRun {
            index,
            scenario,
            landing: landing.map(|run| run.name.clone()),
            cells,
        })
    }
}

/// The label of a scenario's strategy (its `kind`).
pub fn strategy_label(scenario: &Scenario) -> &'static str {
    match scenario.strategy {
        Strategy::OpenLoop { .. } => "open-loop",
        Strategy::ConstantDivergence { .. } => "constant-divergence",
        Strategy::ExcitationStart { .. } => "excitation-start",
        Strategy::DivergenceStart { .. } => "divergence-start",
        Strategy::FixedGain { .. } => "fixed-gain",
        Strategy::AdaptiveGain { .. } => "adaptive-gain",
        Strategy::ExponentialGain { .. } => "exponential-gain",
        Strategy::ScheduledGain { .. } => "scheduled-gain",
    }
}

/// The label of a scenario's estimator: `ekf` (the paper's) or `bias-ekf`
/// (with `[estimator.accel_bias]`), `inverse-depth` / `inverse-depth-bias`
/// (`state_form = "inverse-depth"`), `+imu` when it integrates the IMU.
pub fn estimator_label(scenario: &Scenario) -> &'static str {
    use looming_core::estimation::StateForm;
    let imu = scenario.estimator_input == crate::scenario::EstimatorInput::Imu;
    let inverse = scenario.estimator.state_form == StateForm::InverseDepth;
    match (inverse, scenario.estimator.accel_bias.is_some(), imu) {
        (false, false, false) => "ekf",
        (false, true, false) => "bias-ekf",
        (false, false, true) => "ekf+imu",
        (false, true, true) => "bias-ekf+imu",
        (true, false, false) => "inverse-depth",
        (true, true, false) => "inverse-depth-bias",
        (true, false, true) => "inverse-depth+imu",
        (true, true, true) => "inverse-depth-bias+imu",
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::scenario::builtin;

    fn fig3_with(sweep: &str) -> String {
        format!("{}\n{sweep}", builtin("fig3").unwrap())
    }

    #[test]
    fn runs_are_reproducible_and_independent_of_each_other() {
        let text = fig3_with(
            "[sweep.vary]\n\"vehicle.height_m\" = { uniform = [1.0, 5.0] }\n\"sensor.noise_std_per_s\" = { normal = [0.01, 0.002], min = 0.0 }\n",
        );
        let sweep = Sweep::from_toml(&text).unwrap();
        assert_eq!(sweep.parameters().len(), 2);
        let a = sweep.plan(7, 3).unwrap();
        let b = sweep.plan(7, 3).unwrap();
        assert_eq!(a.scenario, b.scenario);
        assert_eq!(a.cells, b.cells);
        let c = sweep.plan(7, 4).unwrap();
        assert_ne!(a.scenario.vehicle.height_m, c.scenario.vehicle.height_m);
        assert_ne!(a.scenario.vehicle.seed, c.scenario.vehicle.seed);
        let d = sweep.plan(8, 3).unwrap();
        assert_ne!(a.scenario.vehicle.height_m, d.scenario.vehicle.height_m);
        assert_eq!(a.cells[1], a.scenario.vehicle.height_m.to_string());
    }

    #[test]
    fn nested_tables_name_the_same_paths() {
        let quoted = Sweep::from_toml(&fig3_with(
            "[sweep.vary]\n\"vehicle.height_m\" = { uniform = [1.0, 5.0] }\n",
        ))
        .unwrap();
        let nested = Sweep::from_toml(&fig3_with(
            "[sweep.vary.vehicle]\nheight_m = { uniform = [1.0, 5.0] }\n",
        ))
        .unwrap();
        assert_eq!(quoted.parameters(), nested.parameters());
        assert_eq!(
            quoted.plan(1, 2).unwrap().scenario,
            nested.plan(1, 2).unwrap().scenario
        );
    }

    #[test]
    fn absent_settings_and_tables_can_be_varied() {
        let sweep = Sweep::from_toml(&fig3_with(
            "[sweep.vary]\n\"timing.jitter_std_s\" = { uniform = [0.0, 0.002] }\n\"vehicle.wind_mps\" = { uniform = [-1.0, 1.0] }\n",
        ))
        .unwrap();
        let run = sweep.plan(1, 0).unwrap();
        assert!(run.scenario.timing.jitter_std_s > 0.0);
        assert!(run.scenario.vehicle.wind_mps != 0.0);
    }

    #[test]
    fn bad_specs_name_the_setting() {
        for (sweep, says) in [
            (
                "[sweep.vary]\n\"vehicle.heigth_m\" = { uniform = [1.0, 5.0] }\n",
                "vehicle.heigth_m",
            ),
            (
                "[sweep.vary]\n\"vehicle.height_m\" = { uniform = [5.0, 1.0] }\n",
                "empty range",
            ),
            (
                "[sweep.vary]\n\"vehicle.height_m\" = { normal = [2.0, -0.1] }\n",
                "negative",
            ),
            (
                "[sweep.vary]\n\"vehicle.height_m\" = { normal = [2.0, 0.5] }\n",
                "vehicle.height_m",
            ),
            (
                "[sweep.vary]\n\"sensor.kind\" = { uniform = [1.0, 2.0] }\n",
                "only `choice`",
            ),
            ("[sweep]\ncrash_speed = 1.0\n", "sweep.crash_speed"),
            (
                "[sweep.vary]\n\"vehicle.height_m\" = 2.0\n",
                "expected a distribution",
            ),
        ] {
            let error = Sweep::from_toml(&fig3_with(sweep)).unwrap_err().to_string();
            assert!(error.contains(says), "{sweep}: {error}");
            assert!(!error.contains('\n'), "{error}");
        }
    }

    #[test]
    fn landings_are_flown_in_turn() {
        let sweep = Sweep::from_toml(builtin("fig7").unwrap()).unwrap();
        assert!(sweep.has_landings());
        let names: Vec<String> = (0..7)
            .map(|i| sweep.plan(0, i).unwrap().landing.unwrap())
            .collect();
        assert_eq!(names[0], "D-0.1_Z2");
        assert_eq!(names[6], "D-0.1_Z2");
        assert_eq!(names[5], "D-0.3_Z3");
        assert_eq!(sweep.plan(0, 5).unwrap().scenario.vehicle.height_m, 3.0);
    }

    #[test]
    fn whole_tables_can_be_chosen() {
        let sweep = Sweep::from_toml(&fig3_with(
            "[sweep.vary]\nstrategy = { choice = [\n  { kind = \"constant-divergence\", setpoint_per_s = -0.3, kp = 2.0, accel_limit_mps2 = 5.0 },\n  { kind = \"constant-divergence\", setpoint_per_s = -0.1, kp = 1.0, accel_limit_mps2 = 5.0 },\n] }\n",
        ))
        .unwrap();
        let cells: Vec<String> = (0..20)
            .map(|i| sweep.plan(0, i).unwrap().cells[0].clone())
            .collect();
        assert!(cells.contains(&"#0".to_owned()) && cells.contains(&"#1".to_owned()));
    }
}
