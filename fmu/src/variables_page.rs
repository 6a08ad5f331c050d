//! The generated variable table of docs/variables.md, between two HTML-comment markers.

use std::path::Path;

pub const BEGIN: &str = "<!-- variables:begin -->";
pub const END: &str = "<!-- variables:end -->";

/// `text` with the part between the markers replaced by `table` (one blank line on each side,
/// so that Markdown renders the table).
pub fn with_table(text: &str, table: &str) -> Result<String, String> {
    let b = text
        .find(BEGIN)
        .ok_or_else(|| format!("no `{BEGIN}` marker"))?;
    let after_begin = b + BEGIN.len();
    let e = text[after_begin..]
        .find(END)
        .map(|i| after_begin + i)
        .ok_or_else(|| format!("no `{END}` marker after `{BEGIN}`"))?;
    if text[e + END.len()..].contains(BEGIN) {
        return Err(format!("more than one `{BEGIN}` marker"));
    }
    Ok(format!(
        "{}\n\n{}\n{}",
        &text[..after_begin],
        table.trim_end(),
        &text[e..]
    ))
}

fn read(path: &Path) -> Result<String, String> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))
}

/// Rewrites the table in the page at `path`; `Ok(true)` when the file changed.
pub fn update(path: &Path, table: &str) -> Result<bool, String> {
    let text = read(path)?;
    let new = with_table(&text, table).map_err(|e| format!("{}: {e}", path.display()))?;
    if new == text {
        return Ok(false);
    }
    std::fs::write(path, new).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(true)
}

/// Fails when the page's table is not the generated one.
pub fn check(path: &Path, table: &str) -> Result<(), String> {
    let text = read(path)?;
    let new = with_table(&text, table).map_err(|e| format!("{}: {e}", path.display()))?;
    if new == text {
        Ok(())
    } else {
        Err(format!(
            "{}: the variable table is out of date; run `cargo run --release -p fmu -- --no-run --docs`",
            path.display()
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_only_between_the_markers_and_is_idempotent() {
        let text = format!("# T\n\nintro\n{BEGIN}\nold | table\n{END}\n\nmore\n");
        let new = with_table(&text, "| a |\n|---|\n").unwrap();
        assert_eq!(
            new,
            format!("# T\n\nintro\n{BEGIN}\n\n| a |\n|---|\n{END}\n\nmore\n")
        );
        assert_eq!(with_table(&new, "| a |\n|---|\n").unwrap(), new);
    }

    #[test]
    fn refuses_missing_or_doubled_markers() {
        assert!(with_table("no markers", "t").unwrap_err().contains(BEGIN));
        assert!(with_table(&format!("{BEGIN} only"), "t")
            .unwrap_err()
            .contains(END));
        let twice = format!("{BEGIN}{END}{BEGIN}{END}");
        assert!(with_table(&twice, "t")
            .unwrap_err()
            .contains("more than one"));
    }
}
