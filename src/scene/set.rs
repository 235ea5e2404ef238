//! `--set FIELD=VALUE`: any scene field overridden on the command line, by the path the error
//! messages use (`ground.friction`, `supply[0].flow_lpm`, `body[chassis].mass_g`,
//! `actuator[*].channel_area`). The override is written into the TOML document (toml_edit)
//! before it is parsed, so the file's own fields keep their lines and columns in errors, and a
//! value set on the command line goes through exactly the checks a value in the file does.
//!
//! Paths: dot-separated keys; an array of tables (`actuator`, `supply`, `body`, `object`) takes
//! an index `[i]`, a name `[fl]` (its `name` field, or the default name `actuator<i>`) or `[*]`
//! (every one). A table that is missing (`[ground]`, `[sim]`) is created. VALUE is a TOML value
//! (`0.4`, `true`, `[1.0, 0.0, 0.0]`, `"A"`); a bare word that is not one is taken as a string.

use std::path::Path;

use toml_edit::{DocumentMut, Item, Table, TableLike, Value};

use crate::error::{Error, READ_SCENE, Result};

use super::{Overrides, Scene};

/// One `FIELD=VALUE`.
#[derive(Clone, Debug, PartialEq)]
pub struct SetField {
    /// The field path as written.
    pub path: String,
    /// The value as written.
    pub value: String,
}

impl SetField {
    /// Parses `FIELD=VALUE`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let (path, value) = s
            .split_once('=')
            .ok_or_else(|| format!("`{s}` is not FIELD=VALUE, e.g. ground.friction=0.4"))?;
        let (path, value) = (path.trim(), value.trim());
        if path.is_empty() || value.is_empty() {
            return Err(format!(
                "`{s}` is not FIELD=VALUE, e.g. ground.friction=0.4"
            ));
        }
        Ok(Self {
            path: path.to_string(),
            value: value.to_string(),
        })
    }

    /// The override as written on the command line.
    pub fn arg(&self) -> String {
        format!("--set {}={}", self.path, self.value)
    }
}

/// The arrays of tables a path may index, with the default name of element `i`.
const ARRAYS: [&str; 5] = ["actuator", "supply", "body", "object", "obstacle"];

/// One step of a path: a key, and for an array of tables which of its elements.
#[derive(Debug)]
enum Step<'a> {
    Key(&'a str),
    Index(&'a str, Which<'a>),
}

#[derive(Debug)]
enum Which<'a> {
    At(usize),
    Named(&'a str),
    All,
}

fn steps(path: &str) -> std::result::Result<Vec<Step<'_>>, String> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let step = match part.split_once('[') {
            None => Step::Key(part),
            Some((key, rest)) => {
                let inner = rest
                    .strip_suffix(']')
                    .ok_or_else(|| format!("`{part}` has an unclosed `[`"))?;
                let which = if inner == "*" {
                    Which::All
                } else if let Ok(i) = inner.parse::<usize>() {
                    Which::At(i)
                } else if !inner.is_empty() {
                    Which::Named(inner)
                } else {
                    return Err(format!(
                        "`{part}` has an empty index: use [0], [name] or [*]"
                    ));
                };
                Step::Index(key, which)
            }
        };
        match &step {
            Step::Key(k) | Step::Index(k, _) if k.is_empty() => {
                return Err("has an empty key".into());
            }
            _ => {}
        }
        out.push(step);
    }
    Ok(out)
}

/// The TOML value of `raw`: parsed as TOML, or a bare word as a string.
fn value_of(raw: &str) -> Value {
    raw.parse::<Value>().unwrap_or_else(|_| Value::from(raw))
}

/// Writes `set` into `doc`; returns the concrete field paths it wrote (`*` and names resolved
/// to indices), or a message saying why the path does not exist.
fn apply_one(doc: &mut DocumentMut, set: &SetField) -> std::result::Result<Vec<String>, String> {
    let steps = steps(&set.path)?;
    let (last, head) = steps.split_last().expect("split gives at least one part");
    // `position_mm[1]`: one component of an array value (not an array of tables).
    let (leaf, component) = match last {
        Step::Key(leaf) => (*leaf, None),
        Step::Index(leaf, Which::At(k)) if !ARRAYS.contains(leaf) => (*leaf, Some(*k)),
        _ => return Err("ends in an index: name a field, e.g. actuator[0].flow_lpm".into()),
    };
    // Walk to the tables the leaf lives in (several with `[*]`).
    let mut tables: Vec<(String, &mut dyn TableLike)> =
        vec![(String::new(), doc.as_table_mut() as &mut dyn TableLike)];
    for step in head {
        let mut next = Vec::new();
        for (prefix, table) in tables {
            let join = |k: &str| {
                if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                }
            };
            match step {
                Step::Key(k) => {
                    if ARRAYS.contains(k) {
                        return Err(format!(
                            "`{k}` is an array of tables: index it, e.g. {k}[0] or {k}[*]"
                        ));
                    }
                    if table.get(k).is_none() {
                        // A missing table (`[ground]`, `[sim]`) is created.
                        table.insert(k, Item::Table(Table::new()));
                    }
                    let t = table
                        .get_mut(k)
                        .and_then(Item::as_table_like_mut)
                        .ok_or_else(|| format!("`{}` is not a table", join(k)))?;
                    next.push((join(k), t));
                }
                Step::Index(k, which) => {
                    if !ARRAYS.contains(k) {
                        return Err(format!(
                            "`{k}` cannot be indexed: only {} are arrays of tables",
                            ARRAYS.join(", ")
                        ));
                    }
                    let Some(arr) = table.get_mut(k).and_then(Item::as_array_of_tables_mut) else {
                        return Err(format!("the scene has no [[{k}]] table"));
                    };
                    let n = arr.len();
                    let chosen: Vec<usize> = match which {
                        Which::All => (0..n).collect(),
                        Which::At(i) if *i < n => vec![*i],
                        Which::At(i) => {
                            return Err(format!(
                                "index {i} is out of range: the scene has {n} [[{k}]] table(s)"
                            ));
                        }
                        Which::Named(name) => {
                            let found = arr.iter().enumerate().position(|(i, t)| {
                                match t.get("name").and_then(Item::as_str) {
                                    Some(s) => s == *name,
                                    None => *name == format!("{k}{i}"),
                                }
                            });
                            match found {
                                Some(i) => vec![i],
                                None => {
                                    let names: Vec<String> = arr
                                        .iter()
                                        .enumerate()
                                        .map(|(i, t)| {
                                            t.get("name")
                                                .and_then(Item::as_str)
                                                .map_or_else(|| format!("{k}{i}"), str::to_string)
                                        })
                                        .collect();
                                    return Err(format!(
                                        "no [[{k}]] is named `{name}` (names: {})",
                                        names.join(", ")
                                    ));
                                }
                            }
                        }
                    };
                    for (i, t) in arr.iter_mut().enumerate() {
                        if chosen.contains(&i) {
                            next.push((join(&format!("{k}[{i}]")), t as &mut dyn TableLike));
                        }
                    }
                }
            }
        }
        tables = next;
    }
    let value = value_of(&set.value);
    let mut written = Vec::with_capacity(tables.len());
    for (prefix, table) in tables {
        let field = if prefix.is_empty() {
            leaf.to_string()
        } else {
            format!("{prefix}.{leaf}")
        };
        if table
            .get(leaf)
            .is_some_and(|i| i.is_table_like() || i.is_array_of_tables())
        {
            return Err(format!("`{field}` is a table: set one of its fields"));
        }
        match component {
            None => {
                table.insert(leaf, Item::Value(value.clone()));
            }
            Some(k) => {
                let Some(arr) = table.get_mut(leaf).and_then(Item::as_array_mut) else {
                    return Err(format!(
                        "`{field}` is not an array in the scene: set the whole field, e.g. {field}=[…]"
                    ));
                };
                if k >= arr.len() {
                    return Err(format!(
                        "component {k} is out of range: `{field}` has {} components",
                        arr.len()
                    ));
                }
                arr.replace(k, value.clone());
            }
        }
        written.push(match component {
            None => field,
            Some(k) => format!("{field}[{k}]"),
        });
    }
    Ok(written)
}

/// The error for a `--set` that cannot apply: the scene file, the path, and why.
fn bad_set(path: &Path, set: &SetField, message: impl Into<String>) -> Error {
    Error::SceneField {
        path: path.to_path_buf(),
        field: set.path.clone(),
        location: None,
        message: format!("{} (from {})", message.into(), set.arg()),
    }
}

/// `src` with every override written in, each checked on its own so an error names the one at
/// fault: a path that does not exist, a field the scene format does not have, or a value of the
/// wrong type. Returns the new text and, per override, the concrete fields it wrote.
pub fn apply(path: &Path, src: &str, sets: &[SetField]) -> Result<(String, Vec<Vec<String>>)> {
    let mut doc: DocumentMut =
        src.parse()
            .map_err(|e: toml_edit::TomlError| Error::SceneSyntax {
                path: path.to_path_buf(),
                location: e.span().map(|s| super::locate::location_of(src, s.start)),
                message: e
                    .message()
                    .lines()
                    .next()
                    .unwrap_or("invalid TOML")
                    .to_string(),
            })?;
    let mut fields = Vec::with_capacity(sets.len());
    for set in sets {
        let written = apply_one(&mut doc, set).map_err(|m| bad_set(path, set, m))?;
        // The format check (unknown field, wrong type) on the document so far.
        let text = doc.to_string();
        if let Err(e) = toml::from_str::<super::SceneFile>(&text) {
            return Err(bad_set(
                path,
                set,
                e.message().lines().next().unwrap_or("invalid value"),
            ));
        }
        fields.push(written);
    }
    Ok((doc.to_string(), fields))
}

impl Scene {
    /// [`Scene::load`] with `--set` overrides written into the file's text first. A value that
    /// a set put there and that validation rejects is reported as coming from the command line.
    pub fn load_with_sets(path: &Path, overrides: &Overrides, sets: &[SetField]) -> Result<Self> {
        let src = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            action: READ_SCENE,
            source,
        })?;
        Self::parse_with_sets(path, &src, overrides, sets)
    }

    /// [`Scene::parse`] with `--set` overrides.
    pub fn parse_with_sets(
        path: &Path,
        src: &str,
        overrides: &Overrides,
        sets: &[SetField],
    ) -> Result<Self> {
        if sets.is_empty() {
            return Self::parse(path, src, overrides);
        }
        // The file must be valid on its own, so its own errors keep their locations (its
        // flows may be outside a strict envelope: the sets may be what brings them inside).
        let alone = Overrides {
            envelope: Some(super::EnvelopeMode::Warn),
            ..Overrides::default()
        };
        Self::parse(path, src, &alone)?;
        let (text, fields) = apply(path, src, sets)?;
        Self::parse(path, &text, overrides).map_err(|e| match e {
            Error::SceneField {
                path: p,
                field,
                message,
                location,
            } => match sets.iter().zip(&fields).find(|(_, f)| {
                // The field a set wrote, or a part of it (`render.overlays[1]`).
                f.iter().any(|w| {
                    field == *w
                        || field
                            .strip_prefix(w.as_str())
                            .is_some_and(|rest| rest.starts_with(['[', '.']))
                })
            }) {
                Some((set, _)) => Error::SceneField {
                    path: p,
                    field,
                    location: None,
                    message: format!("{message} (from {})", set.arg()),
                },
                None => Error::SceneField {
                    path: p,
                    field,
                    location,
                    message,
                },
            },
            other => other,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SRC: &str = "[[actuator]]\nname = \"a\"\npreset = \"A\"\nflow_lpm = 60\n\n[[actuator]]\npreset = \"B\"\nflow_lpm = 60\nbase_mm = [0.0, 40.0, 0.0]\n";

    fn set(s: &str) -> SetField {
        SetField::parse(s).unwrap()
    }

    #[test]
    fn paths_resolve_indices_names_and_stars() {
        let p = Path::new("s.toml");
        let (_, f) = apply(p, SRC, &[set("actuator[*].flow_lpm=90")]).unwrap();
        assert_eq!(f[0], vec!["actuator[0].flow_lpm", "actuator[1].flow_lpm"]);
        let (_, f) = apply(p, SRC, &[set("actuator[a].segments=4")]).unwrap();
        assert_eq!(f[0], vec!["actuator[0].segments"]);
        // The default name of an unnamed table.
        let (_, f) = apply(p, SRC, &[set("actuator[actuator1].segments=4")]).unwrap();
        assert_eq!(f[0], vec!["actuator[1].segments"]);
        let (text, f) = apply(p, SRC, &[set("sim.duration=2")]).unwrap();
        assert_eq!(f[0], vec!["sim.duration"]);
        assert!(text.contains("duration = 2"), "{text}");
    }

    #[test]
    fn bad_paths_say_why() {
        let p = Path::new("s.toml");
        for (s, needle) in [
            ("actuator[5].flow_lpm=1", "out of range"),
            ("actuator[zz].flow_lpm=1", "named `zz`"),
            ("actuator.flow_lpm=1", "index it"),
            ("sim[0].dt=1", "cannot be indexed"),
            ("body[0].mass_g=1", "no [[body]]"),
            ("ground.frction=0.3", "unknown field"),
            ("actuator[0].flow_lpm=fast", "invalid type"),
        ] {
            let e = apply(p, SRC, &[set(s)]).unwrap_err().to_string();
            assert!(e.contains(needle) && e.contains("--set"), "{s}: {e}");
            assert_eq!(e.lines().count(), 1, "{e}");
        }
        assert!(SetField::parse("noequals").is_err());
        assert!(SetField::parse("=3").is_err());
    }

    #[test]
    fn one_component_of_an_array_field() {
        let p = Path::new("s.toml");
        let (text, f) = apply(p, SRC, &[set("actuator[1].base_mm[1]=35.5")]).unwrap();
        assert_eq!(f[0], vec!["actuator[1].base_mm[1]"]);
        assert!(text.contains("base_mm = [0.0, 35.5, 0.0]"), "{text}");
        let s = Scene::parse_with_sets(
            p,
            SRC,
            &Overrides::default(),
            &[set("actuator[1].base_mm[1]=35.5")],
        )
        .unwrap();
        assert!((s.actuators[1].base.y - 0.0355).abs() < 1e-12);
        for (s, needle) in [
            ("actuator[1].base_mm[3]=1", "component 3 is out of range"),
            ("actuator[0].base_mm[0]=1", "is not an array in the scene"),
            ("actuator[0].flow_lpm[0]=1", "is not an array in the scene"),
        ] {
            let e = apply(p, SRC, &[set(s)]).unwrap_err().to_string();
            assert!(e.contains(needle), "{s}: {e}");
        }
    }
}
