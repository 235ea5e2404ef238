//! Finds where a field is written in a scene file, so errors can name its line and column.

use crate::error::Location;

/// 1-based line and column of byte `offset` in `src`.
pub fn location_of(src: &str, offset: usize) -> Location {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    Location { line, column }
}

/// Location of a dotted field path such as `actuator[1].stiffness` or `render.camera.fov_deg`.
/// Falls back to the nearest enclosing table that is written in the file; `None` if nothing is.
pub fn locate_field(src: &str, field: &str) -> Option<Location> {
    let doc = toml_edit::Document::parse(src).ok()?;
    let mut item = doc.as_item();
    let mut best = None;
    for part in field.split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (k, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        // Prefer the key's span (the start of `stiffness = …`) for leaves.
        let table_key_span = item
            .as_table_like()
            .and_then(|t| t.get_key_value(key))
            .and_then(|(k, _)| k.span());
        let Some(next) = item.get(key) else { break };
        item = next;
        if let Some(span) = table_key_span.or_else(|| item.span()) {
            best = Some(span.start);
        }
        if let Some(i) = index {
            let Some(next) = item.get(i) else { break };
            item = next;
            if let Some(span) = item.span() {
                best = Some(span.start);
            }
        }
    }
    best.map(|o| location_of(src, o))
}

/// The dotted field path (`actuator[0].flow_lpm`, `render.camera.fov_deg`) of the value or key
/// written at byte `offset` of `src`, if the text parses as TOML and something is there: how a
/// type error from the parser gets its field's name.
pub fn field_at(src: &str, offset: usize) -> Option<String> {
    fn inside(span: Option<std::ops::Range<usize>>, offset: usize) -> bool {
        span.is_some_and(|s| s.start <= offset && offset < s.end.max(s.start + 1))
    }
    fn value(v: &toml_edit::Value, offset: usize, path: String) -> String {
        match v {
            toml_edit::Value::InlineTable(t) => t
                .iter()
                .find_map(|(k, x)| {
                    let key = t.key(k).and_then(|k| k.span());
                    (inside(key, offset) || inside(x.span(), offset))
                        .then(|| value(x, offset, format!("{path}.{k}")))
                })
                .unwrap_or(path),
            toml_edit::Value::Array(a) => a
                .iter()
                .enumerate()
                .find_map(|(i, x)| {
                    inside(x.span(), offset).then(|| value(x, offset, format!("{path}[{i}]")))
                })
                .unwrap_or(path),
            _ => path,
        }
    }
    fn table(t: &toml_edit::Table, offset: usize, path: &str) -> Option<String> {
        for (k, item) in t.iter() {
            let p = if path.is_empty() {
                k.to_string()
            } else {
                format!("{path}.{k}")
            };
            let key = t.key(k).and_then(|k| k.span());
            let found = match item {
                toml_edit::Item::Table(sub) => table(sub, offset, &p),
                toml_edit::Item::ArrayOfTables(a) => a
                    .iter()
                    .enumerate()
                    .find_map(|(i, sub)| table(sub, offset, &format!("{p}[{i}]"))),
                toml_edit::Item::Value(v) => (inside(key.clone(), offset)
                    || inside(v.span(), offset))
                .then(|| value(v, offset, p.clone())),
                toml_edit::Item::None => None,
            };
            if found.is_some() {
                return found;
            }
            if inside(key, offset) {
                return Some(p);
            }
        }
        None
    }
    let doc = toml_edit::Document::parse(src).ok()?;
    table(doc.as_table(), offset, "")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_field_at_an_offset() {
        let src = "[sim]\ndt = 0.001\n\n[[actuator]]\npreset = \"A\"\n\n[[actuator]]\nflow_lpm = \"lots\"\n\n[render]\ncamera = { fov_deg = \"wide\", up = [0.0, 1.0, \"z\"] }\n";
        let at = |needle: &str| field_at(src, src.find(needle).unwrap());
        assert_eq!(at("0.001").as_deref(), Some("sim.dt"));
        assert_eq!(at("\"lots\"").as_deref(), Some("actuator[1].flow_lpm"));
        assert_eq!(at("flow_lpm").as_deref(), Some("actuator[1].flow_lpm"));
        assert_eq!(at("\"wide\"").as_deref(), Some("render.camera.fov_deg"));
        assert_eq!(at("\"z\"").as_deref(), Some("render.camera.up[2]"));
        assert_eq!(field_at(src, 0), None, "a table header names no field");
    }

    const SRC: &str = "# c\n[sim]\ndt = 0.001\n\n[[actuator]]\npreset = \"A\"\n\n[[actuator]]\n  stiffness = -1.0\n";

    #[test]
    fn finds_nested_fields() {
        assert_eq!(
            locate_field(SRC, "sim.dt"),
            Some(Location { line: 3, column: 1 })
        );
        assert_eq!(
            locate_field(SRC, "actuator[1].stiffness"),
            Some(Location { line: 9, column: 3 })
        );
    }

    #[test]
    fn falls_back_to_the_enclosing_table() {
        let loc = locate_field(SRC, "actuator[0].flow_lpm").unwrap();
        assert!(loc.line == 5 || loc.line == 6, "{loc:?}");
        assert_eq!(locate_field(SRC, "render.width"), None);
    }
}
