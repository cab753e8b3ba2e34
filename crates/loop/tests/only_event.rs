//! `keep_only_event` (`gid run --only EVENT`): one event of a scenario runs alone, with the
//! checks and metrics that name it and those of the whole run, at the same times; an event the
//! file does not have is refused with the events it has.

use std::path::{Path, PathBuf};

use gid_loop::scenario::{keep_only_event, Scenario};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn interaction() -> toml::Table {
    std::fs::read_to_string(scenarios().join("interaction.toml"))
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn only_the_named_event_and_its_checks_stay() {
    let full = Scenario::from_table(interaction(), "interaction.toml", &scenarios()).unwrap();
    let mut t = interaction();
    keep_only_event(&mut t, "twist").unwrap();
    let alone = Scenario::from_table(t, "interaction.toml", &scenarios()).unwrap();
    assert_eq!(alone.events.keys().collect::<Vec<_>>(), ["twist"]);
    // The event keeps its times: its numbers compare with the full run's.
    assert_eq!(alone.events["twist"].start, full.events["twist"].start);
    assert_eq!(alone.duration, full.duration);
    // Exactly the checks that name the twist, or no event, are left.
    let expected: Vec<&String> = full
        .checks
        .iter()
        .filter(|(_, c)| c.event.as_deref().is_none_or(|e| e == "twist"))
        .map(|(n, _)| n)
        .collect();
    assert!(expected.len() >= 5, "{expected:?}");
    assert_eq!(alone.checks.keys().collect::<Vec<_>>(), expected);
    assert!(alone
        .metrics
        .values()
        .all(|m| m.event.as_deref() == Some("twist")));
    // Plots lose the columns of the events that went; none is left empty.
    for p in &alone.plots {
        assert!(!p.columns.is_empty(), "{}", p.file);
        for c in &p.columns {
            assert!(!c.starts_with("push ") && !c.starts_with("pull "), "{c}");
        }
    }
    let forces = alone
        .plots
        .iter()
        .find(|p| p.file == "interaction_forces.png")
        .unwrap();
    assert_eq!(forces.columns, ["twist torque_z [N m]"]);
}

#[test]
fn an_event_the_file_does_not_have_is_refused_with_its_events() {
    let mut t = interaction();
    let e = keep_only_event(&mut t, "shove").unwrap_err().to_string();
    assert!(
        e.contains("shove") && e.contains("push") && e.contains("twist"),
        "{e}"
    );
}
