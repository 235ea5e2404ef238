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

#[cfg(test)]
mod tests {
    use super::*;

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
