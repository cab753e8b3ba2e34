//! Fuzz-style property tests of the scenario and robot-file loaders: the committed files
//! mutated line by line (a value made NaN, infinite, huge, negative, zero, of the wrong type; a
//! line deleted or duplicated; the text truncated), a few hundred times each from a fixed seed.
//! Every one must give `Ok` or a typed error, never a panic; and a number set to NaN or
//! infinity must be refused by an error that names its key: by the robot-file loader itself,
//! and for scenarios by `gid run` (exit 2, before anything runs), which refuses a non-finite
//! number anywhere in the resolved scenario.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};

use gid_loop::scenario::Scenario;
use gid_robot::RobotFile;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// xorshift64*: a fixed, dependency-free stream, so a failure reproduces.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const TOKENS: &[&str] = &[
    "nan", "inf", "-inf", "-1.0", "0.0", "1e300", "-1e300", "\"x\"", "[]", "true", "[nan]", "{}",
    "1e-320",
];

/// One mutation of `text`; returns the new text and, for a value set to NaN or infinity, the
/// key (leaf name) it was set on.
fn mutate(text: &str, rng: &mut Rng) -> (String, Option<String>) {
    let lines: Vec<&str> = text.lines().collect();
    let values: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            !l.starts_with('#') && !l.starts_with('[') && l.contains(" = ")
        })
        .collect();
    let mut out: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    match rng.below(10) {
        0 => {
            out.remove(rng.below(out.len()));
        }
        1 => {
            let i = rng.below(out.len());
            out.insert(i, out[i].clone());
        }
        2 => {
            let cut = rng.below(text.len());
            let cut = (0..=cut)
                .rev()
                .find(|&c| text.is_char_boundary(c))
                .unwrap_or(0);
            return (text[..cut].to_string(), None);
        }
        _ => {
            let i = values[rng.below(values.len())];
            let (key, old) = out[i].split_once(" = ").expect("a key = value line");
            let key = key.trim().to_string();
            // Only a number (or an array of numbers) made non-finite must be named: a value of
            // another type becoming a number is a type error.
            let array = old.trim_start().starts_with('[');
            let old = old.trim_start_matches(['[', ' ']);
            let numeric = old.starts_with(|c: char| c.is_ascii_digit() || c == '-');
            let token = TOKENS[rng.below(TOKENS.len())];
            out[i] = format!("{key} = {token}");
            let non_finite = if array {
                token == "[nan]"
            } else {
                matches!(token, "nan" | "inf" | "-inf")
            };
            return (out.join("\n"), (non_finite && numeric).then_some(key));
        }
    }
    (out.join("\n"), None)
}

/// Runs `load` on `n` mutations of `file`; a panic fails, and so does a NaN or infinity
/// accepted or refused without its key in the message (by `non_finite`, when given, else by
/// `load`).
type Load<'a> = &'a dyn Fn(&str) -> Result<(), String>;

fn fuzz(file: &Path, n: usize, seed: u64, load: Load<'_>, non_finite: Option<Load<'_>>) {
    let text = std::fs::read_to_string(file).expect("committed file");
    assert!(
        load(&text).is_ok(),
        "{} itself does not load",
        file.display()
    );
    let mut rng = Rng(seed);
    let mut refused = 0;
    for k in 0..n {
        let (m, key) = mutate(&text, &mut rng);
        let r = catch_unwind(AssertUnwindSafe(|| load(&m)))
            .unwrap_or_else(|_| panic!("{} mutation {k} panicked:\n{m}", file.display()));
        if let Some(key) = key {
            let r = match non_finite {
                Some(f) => f(&m),
                None => r,
            };
            match r {
                Ok(()) => panic!(
                    "{} mutation {k}: `{key}` non-finite was accepted",
                    file.display()
                ),
                Err(e) => assert!(
                    e.contains(&key),
                    "{} mutation {k}: `{key}` non-finite refused without naming it: {e}",
                    file.display()
                ),
            }
        }
        refused += usize::from(load(&m).is_err());
    }
    // The mutations must reach the validation, or the test checks nothing.
    assert!(
        refused > n / 4,
        "only {refused} of {n} mutations were refused"
    );
}

#[test]
fn mutated_robot_files_never_panic_and_name_a_non_finite_key() {
    for (f, seed) in [("mobile21.toml", 1), ("panda.toml", 2)] {
        let path = repo().join("robots").join(f);
        let dir = path.parent().expect("dir").to_path_buf();
        let load = |t: &str| {
            RobotFile::from_toml_str(t, &path, &dir)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        fuzz(&path, 150, seed, &load, None);
    }
}

#[test]
fn mutated_scenarios_never_panic_and_name_a_non_finite_key() {
    for (f, seed) in [("interaction.toml", 3), ("panda-impedance.toml", 4)] {
        let path = repo().join("scenarios").join(f);
        let dir = path.parent().expect("dir").to_path_buf();
        let load = |t: &str| {
            let table: toml::Table = toml::from_str(t).map_err(|e| e.to_string())?;
            Scenario::from_table(table, f, &dir)
                .map(|_| ())
                .map_err(|e| e.to_string())
        };
        let tmp = std::env::temp_dir().join(format!("gid-parse-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&tmp).expect("temp dir");
        let run = |t: &str| {
            let file = tmp.join(f);
            std::fs::write(&file, t).expect("write scenario");
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_gid"))
                .arg("run")
                .arg(&file)
                .arg("--out")
                .arg(tmp.join("out"))
                .output()
                .expect("gid runs");
            let err = String::from_utf8_lossy(&out.stderr).to_string();
            match out.status.code() {
                Some(2) => Err(err),
                other => {
                    eprintln!("exit {other:?}: {err}");
                    Ok(())
                }
            }
        };
        fuzz(&path, 150, seed, &load, Some(&run));
        let _ = std::fs::remove_dir_all(&tmp);
    }
}
