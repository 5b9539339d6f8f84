//! The documents cannot drift from the command line: every example command in `README.md` and
//! `docs/*.md` (an indented code line, or a line of a `sh`/`bash`/`shell` fence, that starts
//! with `populace` or `cargo run --release --`) names a subcommand that exists and only flags
//! that its `--help` lists. `docs/scripting.md` is generated and checked by the script tests.

mod run;

use crate::common::{populace, root, text};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One example command found in a document.
#[derive(Debug)]
struct Example {
    /// The document, relative to the repository root.
    file: String,
    /// 1-based line of the command's first line.
    line: usize,
    /// The subcommand, or `None` for `populace` alone (the workstation).
    sub: Option<String>,
    /// Every `--flag` used, as written (without a `=value`).
    flags: Vec<String>,
    /// The command as written (continuation lines joined).
    command: String,
}

/// The documents whose commands are checked.
fn documents() -> Vec<PathBuf> {
    let root = root();
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ is there")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .filter(|p| p.file_name().is_some_and(|n| n != "scripting.md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// The command part of a line that starts an example command, if it is one.
fn command_of(code: &str) -> Option<&str> {
    let t = code.trim();
    if let Some(rest) = t.strip_prefix("cargo run --release --") {
        return Some(rest.trim_start());
    }
    if t == "populace" {
        return Some("");
    }
    t.strip_prefix("populace ").map(str::trim_start)
}

/// The example commands of one document: indented code lines (4 spaces or a tab, outside any
/// fence) and lines inside ```` ```sh ````, ```` ```bash ```` or ```` ```shell ```` fences.
/// A line ending in `\` continues on the next.
fn examples_in(path: &Path) -> Vec<Example> {
    let file = path
        .strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string();
    let body = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{file}: {e}"));
    let lines: Vec<&str> = body.lines().collect();
    let mut out = Vec::new();
    let mut fence: Option<bool> = None; // Some(true): a shell fence, Some(false): any other
    let mut i = 0;
    while i < lines.len() {
        let l = lines[i];
        let start = i;
        i += 1;
        if let Some(info) = l.trim_start().strip_prefix("```") {
            fence = match fence {
                Some(_) => None,
                None => Some(matches!(info.trim(), "sh" | "bash" | "shell")),
            };
            continue;
        }
        let code = match fence {
            Some(true) => l,
            Some(false) => continue,
            None if l.starts_with("    ") || l.starts_with('\t') => l,
            None => continue,
        };
        let Some(first) = command_of(code) else {
            continue;
        };
        let mut command = first.to_string();
        while command.ends_with('\\') && i < lines.len() {
            command.pop();
            command.push(' ');
            command.push_str(lines[i].trim());
            i += 1;
        }
        let (sub, flags) = parse(&command);
        out.push(Example {
            file: file.clone(),
            line: start + 1,
            sub,
            flags,
            command,
        });
    }
    out
}

/// The subcommand and the `--flags` of a command line (after `populace `). Scanning stops at a
/// shell comment, at `&&`, `;` or `||`, and at a lone `--` (what follows is a script's own
/// arguments). Placeholder brackets (`[--json]`, `[--a | --b]`) are read through.
fn parse(command: &str) -> (Option<String>, Vec<String>) {
    let mut sub = None;
    let mut flags = Vec::new();
    for tok in command.split_whitespace() {
        if tok.starts_with('#') || matches!(tok, "&&" | ";" | "||" | "--") {
            break;
        }
        let t = tok.trim_start_matches(['[', '(']);
        if let Some(name) = t.strip_prefix("--") {
            let name: String = name
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            if !name.is_empty() {
                flags.push(format!("--{name}"));
            }
        } else if sub.is_none() && flags.is_empty() && !t.starts_with('-') && !t.is_empty() {
            sub = Some(t.trim_end_matches([']', ')']).to_string());
        }
    }
    (sub, flags)
}

/// True when `help` lists `flag` as a word (`--out` does not match `--output`).
fn lists(help: &str, flag: &str) -> bool {
    help.match_indices(flag).any(|(at, _)| {
        let next = help[at + flag.len()..].chars().next();
        !next.is_some_and(|c| c.is_ascii_alphanumeric() || c == '-')
    })
}

/// The subcommands `populace --help` lists.
fn subcommands(top: &str) -> Vec<String> {
    top.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn every_documented_command_exists_with_its_flags() {
    let dir = tempfile::tempdir().unwrap();
    let help_of = |args: &[&str]| {
        let o = populace(dir.path(), args);
        let (out, err) = text(&o);
        assert!(o.status.success(), "populace {args:?} failed: {err}");
        out
    };
    let top = help_of(&["--help"]);
    let subs = subcommands(&top);
    assert!(
        subs.iter().any(|s| s == "normalize"),
        "could not read the subcommands of `populace --help`:\n{top}"
    );
    let examples: Vec<Example> = documents().iter().flat_map(|p| examples_in(p)).collect();
    for (file, least) in [("README.md", 8), ("docs/normalize.md", 2)] {
        let n = examples.iter().filter(|e| e.file == file).count();
        assert!(
            n >= least,
            "{file}: found only {n} example commands (at least {least} expected): is the extraction broken?"
        );
    }
    let mut helps: BTreeMap<String, String> = BTreeMap::new();
    let mut problems = Vec::new();
    for e in &examples {
        let help = match &e.sub {
            None => &top,
            Some(sub) if !subs.contains(sub) => {
                problems.push(format!(
                    "{}:{}: `populace {}`: there is no subcommand {sub:?} (populace --help lists: {})",
                    e.file,
                    e.line,
                    e.command,
                    subs.join(", ")
                ));
                continue;
            }
            Some(sub) => helps
                .entry(sub.clone())
                .or_insert_with(|| help_of(&[sub.as_str(), "--help"])),
        };
        for flag in &e.flags {
            if !lists(help, flag) {
                problems.push(format!(
                    "{}:{}: flag {flag} is not in `populace {} --help` (command: `populace {}`)",
                    e.file,
                    e.line,
                    e.sub.as_deref().unwrap_or(""),
                    e.command
                ));
            }
        }
    }
    assert!(
        problems.is_empty(),
        "{} documented command(s) do not match the command line:\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
}

#[test]
fn the_extraction_reads_what_the_documents_write() {
    let (sub, flags) = parse(
        "analyze --out db.safetensors [--min-std-mm 1 | --energy 0.99] --report # comment --x",
    );
    assert_eq!(sub.as_deref(), Some("analyze"));
    assert_eq!(
        flags,
        ["--out", "--min-std-mm", "--energy", "--report"].map(String::from)
    );
    let (sub, flags) = parse("run --allow-path /data script.rhai -- ARGS --not-ours");
    assert_eq!(sub.as_deref(), Some("run"));
    assert_eq!(flags, ["--allow-path"].map(String::from));
    let (sub, flags) = parse("--help");
    assert_eq!(sub, None);
    assert_eq!(flags, ["--help"].map(String::from));
    assert_eq!(command_of("    cargo run --release -- demo"), Some("demo"));
    assert_eq!(command_of("    populace"), Some(""));
    assert_eq!(command_of("    populaceX"), None);
    assert!(lists("  --out <OUT>  Output", "--out"));
    assert!(!lists("  --output <O>", "--out"));
    let dir = tempfile::tempdir().unwrap();
    let doc = dir.path().join("x.md");
    std::fs::write(
        &doc,
        "text populace --no\n\n    populace batch --db a \\\n        --count 3\n\n```text\npopulace --no\n```\n```sh\npopulace map --db a\n```\n",
    )
    .unwrap();
    let ex = examples_in(&doc);
    assert_eq!(ex.len(), 2, "{ex:?}");
    assert_eq!((ex[0].line, ex[0].sub.as_deref()), (3, Some("batch")));
    assert_eq!(ex[0].flags, ["--db", "--count"].map(String::from));
    assert_eq!((ex[1].line, ex[1].sub.as_deref()), (10, Some("map")));
}

#[test]
fn the_workstation_guide_lists_the_console_commands_as_help_prints_them() {
    let guide = std::fs::read_to_string(root().join("docs/workstation.md")).unwrap();
    let missing: Vec<&str> = populace::command::HELP
        .lines()
        .skip(1)
        .filter(|l| !guide.contains(l))
        .collect();
    assert!(
        missing.is_empty(),
        "docs/workstation.md's console commands differ from `:help`; missing:\n{}",
        missing.join("\n")
    );
}
