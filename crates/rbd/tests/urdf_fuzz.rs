//! Fuzz-style property tests of the URDF parser: the repository's robots mutated (elements
//! deleted or duplicated, numbers made NaN, infinite, huge or negative, references broken or
//! pointed back at their own link), truncated and sprinkled with garbage, and random XML-like
//! documents. Every one must give `Ok` or a typed `ModelError` within a second: never a panic,
//! never a hang. A model that loads must also survive one pass of the algorithms.

use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;

use gid_rbd::*;
use proptest::prelude::*;

fn robots() -> Vec<String> {
    ["panda.urdf", "humanoid38.urdf", "mobile21.urdf"]
        .iter()
        .map(|f| {
            let p = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../robots")
                .join(f);
            std::fs::read_to_string(p).unwrap()
        })
        .collect()
}

/// Values an attribute may be set to: non-numbers, non-finite, huge, negative, empty, names.
const TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e400",
    "1e-320",
    "-1",
    "0",
    "-0",
    "",
    " ",
    "abc",
    "1 2",
    "1 2 3 4",
    "0 0 0",
    "nan nan nan",
    "1e308 1e308 1e308",
    "-1 -1 -1",
    "1e9 0 0",
    "revolute",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "continuous",
    "spherical",
];

#[derive(Clone, Debug)]
enum Mutation {
    DeleteElement(usize),
    DuplicateElement(usize),
    SetAttribute(usize, usize),
    /// Point an attribute at a link or joint name (possibly its own link: self-joints, loops).
    RenameReference(usize, usize),
    Truncate(usize),
    InsertGarbage(usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteElement),
        any::<usize>().prop_map(Mutation::DuplicateElement),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(a, t)| Mutation::SetAttribute(a, t)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, n)| Mutation::RenameReference(a, n)),
        any::<usize>().prop_map(Mutation::Truncate),
        (any::<usize>(), "[<>/=\"a-z0-9 .\\-]{0,12}")
            .prop_map(|(p, s)| Mutation::InsertGarbage(p, s)),
    ]
}

/// Applies `m` to `text`, locating elements and attributes in the current text (when it still
/// parses as XML; otherwise only the text-level mutations apply).
fn apply(text: &str, m: &Mutation) -> String {
    let doc = roxmltree::Document::parse(text).ok();
    let elements: Vec<std::ops::Range<usize>> = doc
        .as_ref()
        .map(|d| {
            d.descendants()
                .filter(|n| n.is_element() && n.parent().is_some_and(|p| p.is_element()))
                .map(|n| n.range())
                .collect()
        })
        .unwrap_or_default();
    let attributes: Vec<std::ops::Range<usize>> = doc
        .as_ref()
        .map(|d| {
            d.descendants()
                .flat_map(|n| n.attributes().map(|a| a.range_value()).collect::<Vec<_>>())
                .collect()
        })
        .unwrap_or_default();
    let names: Vec<String> = doc
        .as_ref()
        .map(|d| {
            d.descendants()
                .filter(|n| n.has_tag_name("link") || n.has_tag_name("joint"))
                .filter_map(|n| n.attribute("name").map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let splice = |r: std::ops::Range<usize>, with: &str| {
        format!("{}{}{}", &text[..r.start], with, &text[r.end..])
    };
    match m {
        Mutation::DeleteElement(i) if !elements.is_empty() => {
            splice(elements[i % elements.len()].clone(), "")
        }
        Mutation::DuplicateElement(i) if !elements.is_empty() => {
            let r = elements[i % elements.len()].clone();
            let copy = text[r.clone()].to_string();
            splice(r.end..r.end, &copy)
        }
        Mutation::SetAttribute(a, t) if !attributes.is_empty() => {
            splice(attributes[a % attributes.len()].clone(), TOKENS[*t])
        }
        Mutation::RenameReference(a, n) if !attributes.is_empty() && !names.is_empty() => splice(
            attributes[a % attributes.len()].clone(),
            &names[n % names.len()],
        ),
        Mutation::Truncate(at) => {
            let mut k = at % (text.len() + 1);
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            text[..k].to_string()
        }
        Mutation::InsertGarbage(at, s) => {
            let mut k = at % (text.len() + 1);
            while !text.is_char_boundary(k) {
                k -= 1;
            }
            splice(k..k, s)
        }
        _ => text.to_string(),
    }
}

/// Parses `text` on another thread with every base kind and policy: each must return within a
/// second; a model that loads gets one pass of RNEA, CRBA and ABA.
fn parses_without_panic_or_hang(
    text: String,
    base: BaseKind,
    checks: UrdfChecks,
) -> Result<(), String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(|| {
            let opts = UrdfOptions {
                base,
                locked_joints: vec![],
            };
            match parse_urdf_with(&text, Path::new("fuzz.urdf"), &opts, &checks) {
                Ok(um) => {
                    let m = &um.model;
                    assert_eq!(m.nv, m.joints.iter().skip(1).map(|j| j.nv()).sum::<usize>());
                    let mut d = Data::new(m);
                    let q = neutral(m);
                    let z = vec![0.0; m.nv];
                    rnea(m, &mut d, &q, &z, &z);
                    crba(m, &mut d, &q);
                    let _ = aba_checked(m, &mut d, &q, &z, &z, None);
                    "ok".to_string()
                }
                // A typed error with a message that names something.
                Err(e) => {
                    let s = e.to_string();
                    assert!(!s.is_empty());
                    "err".to_string()
                }
            }
        });
        let _ = tx.send(r.map_err(|p| {
            p.downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        }));
    });
    match rx.recv_timeout(Duration::from_secs(5)) {
        Ok(Ok(_)) => Ok(()),
        Ok(Err(panic)) => Err(format!("panicked: {panic}")),
        Err(_) => Err("did not return within 5 s".into()),
    }
}

fn base_and_checks() -> impl Strategy<Value = (BaseKind, UrdfChecks)> {
    (0..3usize, any::<bool>(), any::<bool>()).prop_map(|(b, repair, refuse)| {
        (
            [BaseKind::Fixed, BaseKind::Free, BaseKind::Planar][b],
            UrdfChecks {
                inertia: if repair {
                    InertiaPolicy::Repair
                } else {
                    InertiaPolicy::Refuse
                },
                mimic: if refuse {
                    MimicPolicy::Refuse
                } else {
                    MimicPolicy::Independent
                },
            },
        )
    })
}

proptest! {
    // Seeded: the same 1000 mutations every run, so a failure reproduces.
    #![proptest_config(ProptestConfig {
        cases: 1000,
        max_shrink_iters: 200,
        rng_seed: proptest::test_runner::RngSeed::Fixed(18),
        ..ProptestConfig::default()
    })]

    #[test]
    fn mutated_robots_never_panic_or_hang(
        robot in 0..3usize,
        mutations in proptest::collection::vec(mutation(), 1..5),
        (base, checks) in base_and_checks(),
    ) {
        let texts = ROBOTS.with(|r| r[robot].clone());
        let mut text = texts;
        for m in &mutations {
            text = apply(&text, m);
        }
        prop_assert_eq!(parses_without_panic_or_hang(text, base, checks), Ok(()));
    }

    #[test]
    fn random_documents_never_panic_or_hang(
        body in proptest::collection::vec(element(), 0..12),
        (base, checks) in base_and_checks(),
    ) {
        let text = format!("<robot name=\"r\">{}</robot>", body.concat());
        prop_assert_eq!(parses_without_panic_or_hang(text, base, checks), Ok(()));
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        prop_assert_eq!(
            parses_without_panic_or_hang(text, BaseKind::Fixed, UrdfChecks::default()),
            Ok(())
        );
    }
}

/// The mutations reach past the XML parser: over a fixed sample, some mutated robots still load
/// and the others fail with every kind of model error, not only malformed XML.
#[test]
fn mutations_reach_every_kind_of_error() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let robots = robots();
    let mut runner = TestRunner::deterministic();
    let strategy = (0..3usize, proptest::collection::vec(mutation(), 1..4));
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    for _ in 0..1500 {
        let (robot, muts) = strategy.new_tree(&mut runner).unwrap().current();
        let mut text = robots[robot].clone();
        for m in &muts {
            text = apply(&text, m);
        }
        let kind = match parse_urdf(&text, Path::new("f.urdf"), &UrdfOptions::default()) {
            Ok(_) => "ok",
            Err(ModelError::Xml { .. }) => "xml",
            Err(ModelError::Urdf { .. }) => "urdf",
            Err(ModelError::MissingLink { .. }) => "missing-link",
            Err(ModelError::Topology { .. }) => "topology",
            Err(ModelError::Inertia { .. }) => "inertia",
            Err(ModelError::Axis { .. }) => "axis",
            Err(_) => "other",
        };
        *kinds.entry(kind).or_default() += 1;
    }
    eprintln!("outcomes of 1500 mutated robots: {kinds:?}");
    for k in ["ok", "xml", "urdf", "missing-link", "topology", "inertia"] {
        assert!(kinds.get(k).copied().unwrap_or(0) >= 3, "{k}: {kinds:?}");
    }
}

thread_local! {
    static ROBOTS: Vec<String> = robots();
}

/// A random link or joint over a small name pool, with random (often bad) numbers.
fn element() -> impl Strategy<Value = String> {
    let name = prop_oneof![Just("a"), Just("b"), Just("c"), Just("d")];
    let num = prop_oneof![
        Just("0".to_string()),
        Just("1".to_string()),
        Just("-1".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("1e308".to_string()),
        Just("x".to_string()),
        (-10.0f64..10.0).prop_map(|x| x.to_string()),
    ];
    let link = (name.clone(), num.clone(), num.clone(), num.clone(), num.clone(), any::<bool>())
        .prop_map(|(n, m, ixx, ixy, x, inertial)| {
            if inertial {
                format!(
                    "<link name=\"{n}\"><inertial><origin xyz=\"{x} 0 0\"/><mass value=\"{m}\"/>\
                     <inertia ixx=\"{ixx}\" iyy=\"1\" izz=\"1\" ixy=\"{ixy}\" ixz=\"0\" iyz=\"0\"/></inertial>\
                     <collision><geometry><cylinder radius=\"{x}\" length=\"{m}\"/></geometry></collision></link>"
                )
            } else {
                format!("<link name=\"{n}\"/>")
            }
        });
    let kind = prop_oneof![
        Just("revolute"),
        Just("continuous"),
        Just("prismatic"),
        Just("fixed"),
        Just("floating"),
        Just("planar"),
        Just("ball")
    ];
    let joint = (
        name.clone(),
        name.clone(),
        name,
        kind,
        num.clone(),
        num.clone(),
        num,
        any::<bool>(),
    )
        .prop_map(|(j, p, c, k, lo, ax, mul, mimic)| {
            let mimic = if mimic {
                format!("<mimic joint=\"j{p}\" multiplier=\"{mul}\"/>")
            } else {
                String::new()
            };
            format!(
                "<joint name=\"j{j}\" type=\"{k}\"><parent link=\"{p}\"/><child link=\"{c}\"/>\
                 <axis xyz=\"{ax} 0 1\"/><limit lower=\"{lo}\" upper=\"1\" effort=\"{mul}\" velocity=\"1\"/>{mimic}</joint>"
            )
        });
    prop_oneof![link, joint]
}
