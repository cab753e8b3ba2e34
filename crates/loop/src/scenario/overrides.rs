//! A scenario table before it is read: the defaults of its optional tables, and the value at a
//! dotted path (what `gid run --set key=value` and the Python binding's `run(set=...)` change).

use toml::{Table, Value};

use super::{EventSpec, LoopSpec, PlantSpec};

/// Fills the optional tables a file may leave out (`[loop]`, `[plant]`, an event's spring keys)
/// with their defaults, so that an override of `plant.mass_scale` or `events.pull.stiffness`
/// finds its key in any closed-loop scenario.
pub fn with_defaults(mut table: Table) -> Table {
    if let (Some(Value::Table(events)), Ok(default)) = (
        table.get_mut("events"),
        Table::try_from(EventSpec::default()),
    ) {
        for (_, e) in events.iter_mut() {
            if let Value::Table(e) = e {
                for (k, v) in &default {
                    e.entry(k.clone()).or_insert_with(|| v.clone());
                }
            }
        }
    }
    for (key, default) in [
        ("loop", Table::try_from(LoopSpec::default())),
        ("plant", Table::try_from(PlantSpec::default())),
    ] {
        let Ok(default) = default else { continue };
        match table.get_mut(key) {
            Some(Value::Table(t)) => {
                for (k, v) in default {
                    t.entry(k).or_insert(v);
                }
            }
            Some(_) => {}
            None => {
                table.insert(key.into(), Value::Table(default));
            }
        }
    }
    table
}

/// The value at the dotted path `key` (`plant.mass_scale`, `events.push.force`), or `None` when
/// the table has no such key. An array of tables is entered by an element's `name`:
/// `controller.task.head.stiffness` is the `stiffness` of the `[[controller.task]]` named
/// `head`.
pub fn value_at_mut<'a>(table: &'a mut Table, key: &str) -> Option<&'a mut Value> {
    let mut parts = key.split('.').peekable();
    let mut node = table;
    loop {
        let part = parts.next()?;
        if parts.peek().is_none() {
            return node.get_mut(part);
        }
        node = match node.get_mut(part)? {
            Value::Table(t) => t,
            Value::Array(items) => {
                let name = parts.next()?;
                parts.peek()?;
                items.iter_mut().find_map(|v| match v {
                    Value::Table(t) if t.get("name").and_then(Value::as_str) == Some(name) => {
                        Some(t)
                    }
                    _ => None,
                })?
            }
            _ => return None,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> Table {
        text.parse().expect("test TOML")
    }

    #[test]
    fn paths_reach_tables_and_named_array_elements_only() {
        let mut t = with_defaults(table(
            "duration = 1.0\n[events.push]\nlink = \"hand\"\n\
             [[controller.task]]\nname = \"head\"\nstiffness = 2.0\n",
        ));
        assert_eq!(
            value_at_mut(&mut t, "controller.task.head.stiffness").cloned(),
            Some(Value::Float(2.0))
        );
        // Defaults were laid in: the spring keys of an event, the [plant] table.
        assert!(value_at_mut(&mut t, "events.push.stiffness").is_some());
        assert!(value_at_mut(&mut t, "plant.mass_scale").is_some());
        for missing in [
            "controller.task.tail.stiffness",
            "controller.task.head",
            "duration.x",
            "events..link",
            "nothing",
        ] {
            assert!(value_at_mut(&mut t, missing).is_none(), "{missing}");
        }
    }
}
