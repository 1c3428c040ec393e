//! Escaping for the programs that read what gpu-align writes, beyond the
//! formats whose crates escape for us (csv quotes its fields; plotters and
//! svg escape XML text and attributes): shell words and Markdown cells.

/// `s` as one POSIX shell word: as it is when it holds only characters no
/// shell treats specially, else in single quotes (a `'` inside becomes
/// `'\''`), which the shell takes literally, newlines included.
pub fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+:,@%".contains(c));
    if plain {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// A command line as shell words, so it can be pasted back into a shell.
pub fn command_line(args: impl IntoIterator<Item = impl AsRef<str>>) -> String {
    args.into_iter()
        .map(|a| shell_word(a.as_ref()))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Text as the content of one Markdown table cell: a `|` would end the
/// cell and a line break the row, and `<`, `>`, `&` would be read as HTML,
/// `\`, `*`, `_`, `` ` ``, `[` and `]` as Markdown.
pub fn markdown_cell(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out += "&amp;",
            '<' => out += "&lt;",
            '>' => out += "&gt;",
            '|' | '\\' | '*' | '_' | '`' | '[' | ']' => {
                out.push('\\');
                out.push(c);
            }
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// Text as HTML character data or an attribute value.
pub fn html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_come_back_as_they_went_in() {
        for s in [
            "plain/path-1.0",
            "my dir/x",
            "it's",
            "$(touch pwned)",
            "`id`",
            "a;b",
            "-x",
            "line\nbreak",
            "",
            "\"q\"",
        ] {
            let out = std::process::Command::new("bash")
                .args(["-c", &format!("printf %s {}", shell_word(s))])
                .output()
                .unwrap();
            assert_eq!(String::from_utf8(out.stdout).unwrap(), s, "{s:?}");
        }
    }

    #[test]
    fn a_markdown_cell_cannot_end_its_cell_or_row() {
        let cell = markdown_cell("a|b\nc<script>_x_");
        assert_eq!(cell, r"a\|b c&lt;script&gt;\_x\_");
    }
}
