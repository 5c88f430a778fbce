//! The source tree keeps the architecture: imports run one way, down the order of rooms written
//! in `docs/architecture.md`, and no two files depend on each other, directly or through others.
//!
//! The check reads every file under `src/`, collects the `crate::…` paths it names (in `use`
//! items, brace groups expanded, and inline paths; `$crate::` in macros too) and its `super::…`
//! paths, resolves each to the file that defines the module it reaches, and then fails, naming
//! the two files, on an arrow that runs against the written order or on a cycle between files.
//! Comments are not code: a doc link does not make a dependency. `mod x;` declarations are not
//! arrows either (a room's `mod.rs` declares its files without depending on them); its
//! `pub use` re-exports are.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

/// One source file: its module path below the crate root and its text.
struct Source {
    /// e.g. `src/chip/pcmos.rs`
    file: String,
    /// e.g. `["chip", "pcmos"]`; `["chip"]` for `src/chip/mod.rs`.
    module: Vec<String>,
    text: String,
}

/// The written order: rooms from the top down, then the leaves anyone may use.
#[derive(Debug)]
struct Order {
    layers: Vec<String>,
    leaves: Vec<String>,
}

/// Reads the fenced block ```` ```layers ```` of architecture.md: one room per line, top first;
/// a line `leaves: a b` names the rooms that anyone may use.
fn parse_order(md: &str) -> Result<Order, String> {
    let start = md
        .find("```layers\n")
        .ok_or("docs/architecture.md has no ```layers block")?;
    let body = &md[start + "```layers\n".len()..];
    let end = body.find("```").ok_or("unterminated ```layers block")?;
    let mut layers = Vec::new();
    let mut leaves = Vec::new();
    for line in body[..end].lines() {
        let line = line.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        if let Some(rest) = line.strip_prefix("leaves:") {
            leaves.extend(rest.split_whitespace().map(String::from));
        } else {
            layers.push(line.to_string());
        }
    }
    Ok(Order { layers, leaves })
}

fn collect(dir: &Path, root: &Path, out: &mut Vec<Source>) {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect(&p, root, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            let rel = p.strip_prefix(root).unwrap();
            let mut module: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            let last = module.pop().unwrap();
            let stem = last.trim_end_matches(".rs");
            if stem != "mod" {
                module.push(stem.to_string());
            }
            if module == ["lib"] || module == ["main"] {
                continue; // the crate root and the binary sit above every room
            }
            out.push(Source {
                file: format!("src/{}", rel.display()),
                module,
                text: fs::read_to_string(&p).unwrap(),
            });
        }
    }
}

/// The text without comments (line comments, doc comments, block comments), strings kept.
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let (mut i, mut in_str, mut block) = (0, false, 0usize);
    while i < b.len() {
        let c = b[i];
        if block > 0 {
            if c == b'*' && b.get(i + 1) == Some(&b'/') {
                block -= 1;
                i += 2;
            } else {
                if c == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
            continue;
        }
        if in_str {
            if c == b'\\' {
                i += 2;
                continue;
            }
            if c == b'"' {
                in_str = false;
            }
            out.push(c as char);
            i += 1;
            continue;
        }
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if c == b'/' && b.get(i + 1) == Some(&b'*') {
            block += 1;
            i += 2;
            continue;
        }
        if c == b'"' && !(i > 0 && b[i - 1] == b'\'') {
            in_str = true;
        }
        out.push(c as char);
        i += 1;
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Expand one path tree such as `chip::{bank::LaneBank, pcmos}` into whole paths.
fn expand(tree: &str, prefix: &[String], out: &mut Vec<Vec<String>>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open]
            .split("::")
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        let mut base = prefix.to_vec();
        base.extend(head);
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let (mut depth, mut last) = (0, 0);
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand(&inner[last..i], &base, out);
                    last = i + 1;
                }
                _ => {}
            }
        }
        expand(&inner[last..], &base, out);
    } else {
        let mut p = prefix.to_vec();
        p.extend(
            tree.split(" as ")
                .next()
                .unwrap()
                .split("::")
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from),
        );
        if p.len() > prefix.len() || !prefix.is_empty() {
            out.push(p);
        }
    }
}

/// The module paths (below the crate root) that `src` names.
fn referenced_paths(src: &Source) -> Vec<Vec<String>> {
    let code = strip_comments(&src.text);
    let mut out = Vec::new();
    // `super::` is relative to the file's module; after the first inline module (the tests),
    // `super::` names the file itself and is skipped.
    let here = src.module.clone();
    let is_mod_rs = src.file.ends_with("mod.rs");
    let parent: Vec<String> = if is_mod_rs {
        here[..here.len().saturating_sub(1)].to_vec()
    } else {
        here[..here.len() - 1].to_vec()
    };
    let inline_mod = code.lines().scan(0usize, |pos, l| {
        let start = *pos;
        *pos += l.len() + 1;
        Some((start, l))
    });
    let mut inline_start = code.len();
    for (start, l) in inline_mod {
        let t = l.trim_start();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        if let Some(rest) = t.strip_prefix("mod ")
            && rest.trim_end().ends_with('{')
        {
            inline_start = start;
            break;
        }
    }
    // The binary's `cli` modules reach the library as `psoc::`, which names the same files.
    for (anchor, base) in [
        ("crate::", Vec::new()),
        ("psoc::", Vec::new()),
        ("super::", parent),
    ] {
        let mut from = 0;
        while let Some(k) = code[from..].find(anchor) {
            let at = from + k;
            from = at + anchor.len();
            let prev = code[..at].chars().next_back();
            if prev.is_some_and(|c| is_ident(c) || c == ':') && !code[..at].ends_with('$') {
                continue;
            }
            if anchor == "super::" && at >= inline_start {
                continue;
            }
            // Take the path tree: identifiers, `::`, and one balanced brace group.
            let rest = &code[from..];
            let mut end = 0;
            let mut depth = 0;
            for (i, c) in rest.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth > 0 => depth -= 1,
                    _ if depth > 0 => {}
                    c if is_ident(c) || c == ':' => {}
                    _ => {
                        end = i;
                        break;
                    }
                }
                end = i + c.len_utf8();
            }
            let tree = rest[..end].trim_end_matches(':');
            expand(tree, &base, &mut out);
        }
    }
    // `use` items with a path relative to this module (`use c::C;` in a `mod.rs`, `self::`).
    for stmt in code[..inline_start].split(';') {
        let t = stmt.trim_start();
        let t = t
            .strip_prefix("pub(crate) ")
            .or_else(|| t.strip_prefix("pub "))
            .unwrap_or(t);
        let Some(tree) = t.strip_prefix("use ") else {
            continue;
        };
        let tree = tree.trim();
        let tree = tree.strip_prefix("self::").unwrap_or(tree);
        if ["crate::", "super::", "$crate::"]
            .iter()
            .any(|a| tree.starts_with(a))
        {
            continue;
        }
        expand(tree, &here, &mut out);
    }
    out
}

/// The file a path reaches: the longest prefix of it that is a module with a file.
fn resolve<'a>(path: &[String], files: &'a BTreeMap<Vec<String>, String>) -> Option<&'a String> {
    (1..=path.len()).rev().find_map(|n| files.get(&path[..n]))
}

/// Every violation of the written order, and every cycle, as messages naming the files.
fn check(sources: &[Source], order: &Order) -> Vec<String> {
    let files: BTreeMap<Vec<String>, String> = sources
        .iter()
        .map(|s| (s.module.clone(), s.file.clone()))
        .collect();
    let room_of: BTreeMap<&String, &String> = sources.iter().map(|s| (&s.file, &s.module[0])).collect();
    let rank = |room: &str| order.layers.iter().position(|r| r == room);
    let mut errors = Vec::new();
    let rooms: BTreeSet<&String> = sources.iter().map(|s| &s.module[0]).collect();
    for room in &rooms {
        if rank(room).is_none() && !order.leaves.contains(room) {
            errors.push(format!(
                "room `{room}` (src/{room}) is not in the order of docs/architecture.md"
            ));
        }
    }
    let mut graph: BTreeMap<&String, BTreeSet<&String>> = BTreeMap::new();
    for s in sources {
        let deps = graph.entry(&s.file).or_default();
        for p in referenced_paths(s) {
            if let Some(target) = resolve(&p, &files)
                && *target != s.file
            {
                deps.insert(target);
            }
        }
    }
    for (from, tos) in &graph {
        let rf = room_of[from];
        for to in tos {
            let rt = room_of[to];
            if rf == rt || order.leaves.contains(rt) && !order.leaves.contains(rf) {
                continue;
            }
            let ok = match (rank(rf), rank(rt)) {
                (Some(a), Some(b)) => a < b,
                // Leaves use leaves further down their own list only.
                _ => {
                    let (a, b) = (
                        order.leaves.iter().position(|r| r == rf),
                        order.leaves.iter().position(|r| r == rt),
                    );
                    matches!((a, b), (Some(a), Some(b)) if a < b)
                }
            };
            if !ok {
                errors.push(format!(
                    "{from} uses {to}: `{rf}` may not depend on `{rt}` (order in docs/architecture.md)"
                ));
            }
        }
    }
    // Cycles between files: depth-first search with colours; report each back edge's cycle.
    let mut colour: BTreeMap<&String, u8> = BTreeMap::new();
    let mut stack: Vec<&String> = Vec::new();
    fn dfs<'a>(
        n: &'a String,
        g: &BTreeMap<&'a String, BTreeSet<&'a String>>,
        colour: &mut BTreeMap<&'a String, u8>,
        stack: &mut Vec<&'a String>,
        errors: &mut Vec<String>,
    ) {
        colour.insert(n, 1);
        stack.push(n);
        for m in g.get(n).into_iter().flatten() {
            match colour.get(m).copied().unwrap_or(0) {
                0 => dfs(m, g, colour, stack, errors),
                1 => {
                    let i = stack.iter().position(|x| x == m).unwrap();
                    let cyc: Vec<&str> = stack[i..].iter().map(|s| s.as_str()).collect();
                    errors.push(format!("import cycle: {} -> {}", cyc.join(" -> "), m));
                }
                _ => {}
            }
        }
        stack.pop();
        colour.insert(n, 2);
    }
    for n in graph.keys() {
        if colour.get(n).copied().unwrap_or(0) == 0 {
            dfs(n, &graph, &mut colour, &mut stack, &mut errors);
        }
    }
    errors
}

fn crate_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn imports_follow_the_written_order_and_form_no_cycle() {
    let md = fs::read_to_string(crate_root().join("docs/architecture.md")).unwrap();
    let order = parse_order(&md).unwrap();
    let mut sources = Vec::new();
    let src = crate_root().join("src");
    collect(&src, &src, &mut sources);
    assert!(
        sources.len() > 50,
        "found only {} files under src/",
        sources.len()
    );
    let errors = check(&sources, &order);
    assert!(
        errors.is_empty(),
        "architecture violations:\n{}",
        errors.join("\n")
    );
}

#[test]
fn src_holds_only_the_crate_roots_and_leaves_and_every_room_says_what_it_models() {
    let md = fs::read_to_string(crate_root().join("docs/architecture.md")).unwrap();
    let order = parse_order(&md).unwrap();
    let src = crate_root().join("src");
    for e in fs::read_dir(&src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if p.is_dir() {
            assert!(
                order.layers.contains(&name) || order.leaves.contains(&name),
                "src/{name}/ is not in the order"
            );
            let m = fs::read_to_string(p.join("mod.rs")).unwrap_or_default();
            assert!(
                m.starts_with("//!"),
                "src/{name}/mod.rs must open with a //! doc saying what the room models"
            );
        } else {
            assert!(
                ["lib", "main"].contains(&name.as_str())
                    || order.leaves.contains(&name)
                    || order.layers.contains(&name),
                "src/{name}.rs: only lib.rs, main.rs and the leaves of the order may sit in src/"
            );
        }
    }
}

/// The checker itself: it must see an upward arrow, a cycle through a room's `mod.rs`, and a
/// path hidden in a brace group, and must not see doc links or `mod` declarations.
#[test]
fn the_checker_catches_what_it_exists_for() {
    let order = Order {
        layers: vec!["top".into(), "low".into()],
        leaves: vec!["error".into()],
    };
    let src = |file: &str, module: &[&str], text: &str| Source {
        file: file.into(),
        module: module.iter().map(|s| s.to_string()).collect(),
        text: text.into(),
    };
    let clean = vec![
        src("src/top/mod.rs", &["top"], "//! Top.\npub mod a;\n"),
        src(
            "src/top/a.rs",
            &["top", "a"],
            "use crate::low::b::B;\nuse crate::error::Error;\n",
        ),
        src(
            "src/low/mod.rs",
            &["low"],
            "//! Low. See [`crate::top::a`].\npub mod b;\n",
        ),
        src(
            "src/low/b.rs",
            &["low", "b"],
            "pub struct B;\n// crate::top::a is not code\n",
        ),
        src("src/error.rs", &["error"], "pub struct Error;\n"),
    ];
    assert_eq!(check(&clean, &order), Vec::<String>::new());

    let mut upward = clean;
    upward[3].text = "use crate::{error::Error, top::a};\n".into();
    let e = check(&upward, &order);
    assert!(
        e.iter().any(|m| m.contains("src/low/b.rs uses src/top/a.rs")),
        "{e:?}"
    );

    let cyclic = vec![
        src(
            "src/low/mod.rs",
            &["low"],
            "//! Low.\npub mod b;\npub mod c;\npub use c::C;\n",
        ),
        src("src/low/b.rs", &["low", "b"], "use super::C;\npub struct B;\n"),
        src(
            "src/low/c.rs",
            &["low", "c"],
            "pub struct C(crate::low::b::B);\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n",
        ),
    ];
    let e = check(&cyclic, &order);
    assert!(
        e.iter()
            .any(|m| m.starts_with("import cycle") && m.contains("src/low/b.rs")),
        "{e:?}"
    );
}

/// The CLI only parses arguments and calls the library, so nothing but the binary may depend on
/// it: no integration test or bench names `psoc::cli` (ripgrep's rule). A test that did would
/// pin a flag struct instead of the behaviour behind it.
#[test]
fn no_test_or_bench_depends_on_the_cli() {
    let mut offenders = Vec::new();
    for dir in ["tests", "benches"] {
        let mut files = Vec::new();
        let mut stack = vec![crate_root().join(dir)];
        while let Some(d) = stack.pop() {
            for e in fs::read_dir(&d).unwrap() {
                let p = e.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|x| x == "rs") {
                    files.push(p);
                }
            }
        }
        for f in files {
            if f.file_name().is_some_and(|n| n == "architecture.rs") {
                continue; // this file names the path it forbids
            }
            let text = strip_comments(&fs::read_to_string(&f).unwrap());
            if text.contains("psoc::cli") {
                offenders.push(f.display().to_string());
            }
        }
    }
    assert!(offenders.is_empty(), "these files use psoc::cli: {offenders:?}");
}
