//! The commands the README and docs/ show a reader, checked against the CLI.

use std::path::{Path, PathBuf};

use clap::Parser;

/// The `gpu-align …` command lines of a Markdown file's code blocks, a
/// trailing `\` joining a line to the next and a ` #` comment cut off.
/// Lines with shell syntax (variables, pipes, loops, redirections) or a
/// placeholder `…` are left out: they are not one command as written.
fn commands(text: &str) -> Vec<String> {
    let (mut code, mut line, mut found) = (false, String::new(), vec![]);
    for raw in text.lines() {
        if raw.trim_start().starts_with("```") {
            code = !code;
            line.clear();
            continue;
        }
        if !code {
            continue;
        }
        let part = raw.split(" #").next().unwrap_or_default().trim_end();
        match part.strip_suffix('\\') {
            Some(head) => line.push_str(head),
            None => {
                line.push_str(part);
                let command = std::mem::take(&mut line);
                let command = command.trim();
                let shell = command.contains(['$', '|', ';', '&', '<', '>', '`', '…']);
                if command.starts_with("gpu-align ") && !shell && !command.contains("...") {
                    found.push(command.to_owned());
                }
            }
        }
    }
    found
}

/// A command line split into words as a shell would, quotes removed.
fn words(command: &str) -> Vec<String> {
    let (mut words, mut word, mut quote, mut open) = (vec![], String::new(), None, false);
    for c in command.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) => word.push(c),
            (None, '"' | '\'') => (quote, open) = (Some(c), true),
            (None, c) if c.is_whitespace() => {
                if open || !word.is_empty() {
                    words.push(std::mem::take(&mut word));
                }
                open = false;
            }
            (None, c) => word.push(c),
        }
    }
    if open || !word.is_empty() {
        words.push(word);
    }
    words
}

fn docs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    files.push(root.join("README.md"));
    files.sort();
    files
}

/// Every command of README.md's and docs/*.md's code blocks parses: a
/// flag renamed or removed fails here rather than for a reader.
#[test]
fn the_docs_commands_parse() {
    let mut checked = 0;
    for file in docs() {
        let text = std::fs::read_to_string(&file).unwrap();
        for command in commands(&text) {
            match super::Cli::try_parse_from(words(&command)) {
                Ok(_) => {}
                Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelp => {}
                Err(e) => panic!("{}: {command}\n{e}", file.display()),
            }
            checked += 1;
        }
    }
    assert!(checked >= 50, "only {checked} commands found");
}

#[test]
fn words_are_split_as_a_shell_would() {
    let split = words(r#"gpu-align x --label "v6 pick, disc 256" --a 'b c' """#);
    assert_eq!(
        split,
        [
            "gpu-align",
            "x",
            "--label",
            "v6 pick, disc 256",
            "--a",
            "b c",
            ""
        ]
    );
    let text = "```sh\ngpu-align a \\\n    --b 1  # c\nGPU=1 gpu-align d\n```\ngpu-align e\n";
    assert_eq!(commands(text), ["gpu-align a     --b 1"]);
}
