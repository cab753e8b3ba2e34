//! Scenario files: the built-in ones (embedded in the binary), loading a file, laying the file
//! over its kind's defaults, and `--set key=value` overrides by dotted path.
//!
//! A scenario is a TOML table with at least `kind` (which runner module runs it) and
//! `duration` (simulated seconds). Everything else belongs to the kind. Each kind supplies a
//! complete default table; the file may only name keys that exist there (so a typo is an
//! error, not a silently ignored value), and so may `--set`. The resolved table (defaults, then
//! file, then `--set`) is what the kind deserializes and what `gid run` writes back as
//! `scenario.toml` next to the results.

use std::path::Path;

use serde::{de::DeserializeOwned, Serialize};
use toml::{Table, Value};

use super::error::RunError;

/// A built-in scenario: its name and its TOML text.
pub struct Builtin {
    /// Name given to `gid run`.
    pub name: &'static str,
    /// The file's text.
    pub text: &'static str,
}

/// The built-in scenarios, in the order `gid scenarios` lists them.
pub const BUILTINS: &[Builtin] = &[
    Builtin {
        name: "iju-angle",
        text: include_str!("../../../../scenarios/iju-angle.toml"),
    },
    Builtin {
        name: "iju-torque-step",
        text: include_str!("../../../../scenarios/iju-torque-step.toml"),
    },
    Builtin {
        name: "panda-impedance",
        text: include_str!("../../../../scenarios/panda-impedance.toml"),
    },
    Builtin {
        name: "interaction",
        text: include_str!("../../../../scenarios/interaction.toml"),
    },
    Builtin {
        name: "grasp",
        text: include_str!("../../../../scenarios/grasp.toml"),
    },
    Builtin {
        name: "humanoid-stand",
        text: include_str!("../../../../scenarios/humanoid-stand.toml"),
    },
];

/// A scenario as read, before defaults and overrides.
pub struct Source {
    /// Built-in name or the file's stem.
    pub name: String,
    /// The directory its relative paths are read from.
    pub dir: std::path::PathBuf,
    /// Its table.
    pub table: Table,
}

/// Finds `spec` among the built-ins, else reads it as a file.
pub fn load(spec: &str) -> Result<Source, RunError> {
    if let Some(b) = BUILTINS.iter().find(|b| b.name == spec) {
        return Ok(Source {
            dir: std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios"),
            name: b.name.to_string(),
            table: parse(b.name, b.text)?,
        });
    }
    let path = Path::new(spec);
    if !path.exists() {
        return Err(RunError::UnknownScenario {
            name: spec.to_string(),
            known: BUILTINS.iter().map(|b| b.name).collect(),
        });
    }
    let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| spec.to_string());
    Ok(Source {
        name,
        dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        table: parse(spec, &text)?,
    })
}

/// Parses TOML text into a table.
pub fn parse(scenario: &str, text: &str) -> Result<Table, RunError> {
    text.parse::<Table>().map_err(|e| RunError::Parse {
        scenario: scenario.to_string(),
        message: e.to_string(),
    })
}

/// Deserializes a resolved scenario table into a kind's typed configuration (use
/// `#[serde(deny_unknown_fields)]` on it); a mismatch is bad input naming the key.
pub fn from_table<T: DeserializeOwned>(table: &Table) -> Result<T, RunError> {
    Value::Table(table.clone())
        .try_into()
        .map_err(|e: toml::de::Error| RunError::invalid("scenario", e.message()))
}

/// Serializes a kind's default configuration into its default table.
pub fn to_table<T: Serialize>(value: &T) -> Table {
    // Plain structs of numbers, strings and tables always serialize; an empty table would make
    // every scenario key unknown, which the kind's tests would catch at once.
    Table::try_from(value).unwrap_or_default()
}

/// The first number of `table` that is not finite (NaN or ±inf), as its dotted key (array
/// entries by index, e.g. `controller.task[2].stiffness[0]`) and value. No scenario value has a
/// meaning as NaN or infinity, so a run refuses them where they enter (exit 2).
pub fn first_non_finite(table: &Table) -> Option<(String, f64)> {
    fn walk(v: &Value, key: String) -> Option<(String, f64)> {
        match v {
            Value::Float(x) if !x.is_finite() => Some((key, *x)),
            Value::Table(t) => t.iter().find_map(|(k, v)| {
                walk(
                    v,
                    if key.is_empty() {
                        k.clone()
                    } else {
                        format!("{key}.{k}")
                    },
                )
            }),
            Value::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, v)| walk(v, format!("{key}[{i}]"))),
            _ => None,
        }
    }
    table.iter().find_map(|(k, v)| walk(v, k.clone()))
}

/// The one-sentence description of a scenario table (`description`), or an empty string.
pub fn description(table: &Table) -> &str {
    table
        .get("description")
        .and_then(Value::as_str)
        .unwrap_or("")
}

/// The `kind` string of a scenario table.
pub fn kind(table: &Table) -> Option<&str> {
    table.get("kind").and_then(Value::as_str)
}

/// Lays `top` over `base` in place. Every key of `top` must exist in `base` with a
/// value of the same type (an integer is accepted where a float is expected).
pub fn overlay(base: &mut Table, top: &Table, prefix: &str, origin: &str) -> Result<(), RunError> {
    for (key, value) in top {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        let Some(slot) = base.get_mut(key) else {
            return Err(RunError::UnknownKey {
                key: path,
                origin: origin.to_string(),
            });
        };
        match (slot, value) {
            (Value::Table(b), Value::Table(o)) => overlay(b, o, &path, origin)?,
            (slot, value) => *slot = coerce(&path, slot, value.clone())?,
        }
    }
    Ok(())
}

/// Converts `value` to the type of `slot`, or says why not.
fn coerce(key: &str, slot: &Value, value: Value) -> Result<Value, RunError> {
    let ok = match (slot, &value) {
        (Value::Float(_), Value::Integer(i)) => return Ok(Value::Float(*i as f64)),
        (Value::Float(_), Value::Float(_))
        | (Value::Integer(_), Value::Integer(_))
        | (Value::Boolean(_), Value::Boolean(_))
        | (Value::String(_), Value::String(_))
        | (Value::Array(_), Value::Array(_))
        | (Value::Datetime(_), Value::Datetime(_)) => true,
        _ => false,
    };
    if ok {
        Ok(value)
    } else {
        Err(RunError::WrongType {
            key: key.to_string(),
            expected: type_name(slot),
            found: value.to_string(),
        })
    }
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "true or false",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Applies one `--set key=value` to the resolved table. The key is a dotted path that must
/// exist; the value is read as the type the key already holds (a bare word for a string, TOML
/// syntax for an array).
pub fn apply_set(table: &mut Table, arg: &str) -> Result<(), RunError> {
    let Some((key, raw)) = arg.split_once('=') else {
        return Err(RunError::BadSet(arg.to_string()));
    };
    let key = key.trim();
    let raw = raw.trim();
    if key.is_empty() {
        return Err(RunError::BadSet(arg.to_string()));
    }
    if key == "kind" {
        return Err(RunError::invalid(
            "kind",
            "the kind of a scenario cannot be --set",
        ));
    }
    let slot =
        gid_loop::scenario::value_at_mut(table, key).ok_or_else(|| RunError::UnknownKey {
            key: key.to_string(),
            origin: "--set".to_string(),
        })?;
    *slot = parse_value(key, slot, raw)?;
    Ok(())
}

fn parse_value(key: &str, slot: &Value, raw: &str) -> Result<Value, RunError> {
    let wrong = || RunError::WrongType {
        key: key.to_string(),
        expected: type_name(slot),
        found: raw.to_string(),
    };
    match slot {
        Value::Float(_) => raw.parse::<f64>().map(Value::Float).map_err(|_| wrong()),
        Value::Integer(_) => raw.parse::<i64>().map(Value::Integer).map_err(|_| wrong()),
        Value::Boolean(_) => raw.parse::<bool>().map(Value::Boolean).map_err(|_| wrong()),
        Value::String(_) => {
            let unquoted = raw
                .strip_prefix('"')
                .and_then(|s| s.strip_suffix('"'))
                .unwrap_or(raw);
            Ok(Value::String(unquoted.to_string()))
        }
        Value::Table(_) => Err(RunError::WrongType {
            key: key.to_string(),
            expected: "a table (set its keys one by one, e.g. key.sub=value)",
            found: raw.to_string(),
        }),
        Value::Array(_) | Value::Datetime(_) => {
            let parsed: Table = format!("v = {raw}").parse().map_err(|_| wrong())?;
            let value = parsed.get("v").cloned().ok_or_else(wrong)?;
            coerce(key, slot, value)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> Table {
        r#"
            kind = "k"
            duration = 1.0
            seed = 3
            name = "x"
            [plant]
            mass = 2.0
            on = true
            gains = [1.0, 2.0]
        "#
        .parse()
        .unwrap()
    }

    #[test]
    fn set_replaces_existing_values_with_their_type() {
        let mut t = base();
        apply_set(&mut t, "plant.mass=3").unwrap();
        apply_set(&mut t, "seed=9").unwrap();
        apply_set(&mut t, "plant.on=false").unwrap();
        apply_set(&mut t, "name=hello").unwrap();
        apply_set(&mut t, "plant.gains=[3, 4.5]").unwrap();
        assert_eq!(t["plant"]["mass"].as_float(), Some(3.0));
        assert_eq!(t["seed"].as_integer(), Some(9));
        assert_eq!(t["plant"]["on"].as_bool(), Some(false));
        assert_eq!(t["name"].as_str(), Some("hello"));
        assert_eq!(t["plant"]["gains"].as_array().unwrap().len(), 2);
    }

    #[test]
    fn set_refuses_unknown_keys_and_wrong_types_naming_the_key() {
        let mut t = base();
        let e = apply_set(&mut t, "plant.masss=3").unwrap_err();
        assert!(matches!(&e, RunError::UnknownKey { key, .. } if key == "plant.masss"));
        let e = apply_set(&mut t, "duration.x=3").unwrap_err();
        assert!(matches!(&e, RunError::UnknownKey { key, .. } if key == "duration.x"));
        let e = apply_set(&mut t, "plant.mass=heavy").unwrap_err();
        assert!(e.to_string().contains("plant.mass"), "{e}");
        assert!(matches!(e, RunError::WrongType { .. }));
        let e = apply_set(&mut t, "seed=1.5").unwrap_err();
        assert!(matches!(e, RunError::WrongType { .. }));
        assert!(matches!(
            apply_set(&mut t, "plant"),
            Err(RunError::BadSet(_))
        ));
        assert!(matches!(
            apply_set(&mut t, "plant=1"),
            Err(RunError::WrongType { .. })
        ));
        assert!(apply_set(&mut t, "kind=other").is_err());
    }

    #[test]
    fn overlay_checks_keys_and_types() {
        let mut t = base();
        let o: Table = "duration = 2\n[plant]\nmass = 5.5".parse().unwrap();
        overlay(&mut t, &o, "", "file").unwrap();
        assert_eq!(t["duration"].as_float(), Some(2.0));
        assert_eq!(t["plant"]["mass"].as_float(), Some(5.5));
        let bad: Table = "[plant]\nmas = 1.0".parse().unwrap();
        let e = overlay(&mut t, &bad, "", "file").unwrap_err();
        assert!(matches!(&e, RunError::UnknownKey { key, .. } if key == "plant.mas"));
        let bad: Table = "[plant]\non = 1".parse().unwrap();
        assert!(matches!(
            overlay(&mut t, &bad, "", "file"),
            Err(RunError::WrongType { .. })
        ));
    }

    #[test]
    fn builtins_parse_and_name_their_kind() {
        for b in BUILTINS {
            let t = parse(b.name, b.text).unwrap();
            // A file without a kind is a closed-loop scenario: it names its robot file.
            assert!(
                kind(&t).is_some() || t.contains_key("robot"),
                "{} has neither a kind nor a robot",
                b.name
            );
            assert!(!description(&t).is_empty(), "{} has no description", b.name);
        }
    }
}
