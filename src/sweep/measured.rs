//! A user's measured frequencies: a CSV with at least the columns `scene,flow_lpm,frequency_hz`
//! (header first, any column order, no quoting), overlaid on the sweep figure.

use std::path::Path;

use crate::error::{Error, Result};

/// One measured point.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// Scene stem it belongs to (e.g. `model_d`).
    pub scene: String,
    /// Flow (L/min).
    pub flow_lpm: f64,
    /// Measured frequency (Hz).
    pub frequency_hz: f64,
}

/// Reads and checks a measured-points CSV.
pub fn read_measured(path: &Path) -> Result<Vec<Measured>> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        action: crate::error::READ_INPUT,
        source,
    })?;
    parse_measured(path, &text)
}

fn bad(path: &Path, line: usize, message: String) -> Error {
    Error::SceneSyntax {
        path: path.to_path_buf(),
        location: Some(crate::error::Location { line, column: 1 }),
        message,
    }
}

/// Parses measured-points CSV text; `path` names it in errors.
pub fn parse_measured(path: &Path, text: &str) -> Result<Vec<Measured>> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Err(bad(
            path,
            1,
            "is empty: it needs a header with scene,flow_lpm,frequency_hz".into(),
        ));
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let col = |name: &str| {
        cols.iter().position(|c| *c == name).ok_or_else(|| bad(path, 1, format!("missing column `{name}`: the header must contain scene,flow_lpm,frequency_hz (has {})", cols.join(","))))
    };
    let (ci_scene, ci_flow, ci_freq) = (col("scene")?, col("flow_lpm")?, col("frequency_hz")?);
    let mut out = Vec::new();
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |c: usize, name: &str| {
            cells.get(c).copied().ok_or_else(|| {
                bad(
                    path,
                    i + 1,
                    format!("column `{name}` is missing on this row"),
                )
            })
        };
        let num = |c: usize, name: &str| -> Result<f64> {
            let v = get(c, name)?;
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    bad(
                        path,
                        i + 1,
                        format!("column `{name}`: `{v}` is not a number"),
                    )
                })
        };
        out.push(Measured {
            scene: get(ci_scene, "scene")?.to_string(),
            flow_lpm: num(ci_flow, "flow_lpm")?,
            frequency_hz: num(ci_freq, "frequency_hz")?,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_columns_in_any_order() {
        let m = parse_measured(
            Path::new("m.csv"),
            "frequency_hz,scene,flow_lpm\n3.1,model_c,30\n\n3.2,model_c,60\n",
        )
        .unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(
            m[1],
            Measured {
                scene: "model_c".into(),
                flow_lpm: 60.0,
                frequency_hz: 3.2
            }
        );
    }

    #[test]
    fn names_file_line_and_column() {
        let e = parse_measured(Path::new("m.csv"), "scene,flow_lpm\nmodel_c,30\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("m.csv:1:1") && e.contains("frequency_hz"),
            "{e}"
        );
        let e = parse_measured(
            Path::new("m.csv"),
            "scene,flow_lpm,frequency_hz\nmodel_c,30,3.1\nmodel_c,abc,3\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("m.csv:3:1") && e.contains("flow_lpm") && e.contains("abc"),
            "{e}"
        );
    }
}
