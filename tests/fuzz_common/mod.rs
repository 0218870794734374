//! Structural mutations of TOML and JSON files for the pipeline fuzz harness, and a bounded
//! runner for the binary.
//!
//! A file is parsed into a [`Node`] tree (one shape for both formats), one [`Mutation`] is
//! applied to a node chosen by index, and the tree is written back. Text mutations (bytes
//! flipped, files truncated, number tokens replaced by spellings a parsed tree cannot hold)
//! work on the bytes instead.

#![allow(dead_code)] // each test binary uses its own part

use std::fs::File;
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;

/// Cases per property: `SERVOPT_FUZZ_CASES` when set, else `default`.
pub fn cases(default: u32) -> u32 {
    std::env::var("SERVOPT_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One shape for TOML and JSON documents. Map keys keep their order.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    Int(i128),
    Float(f64),
    Str(String),
    Bool(bool),
    Arr(Vec<Node>),
    Map(Vec<(String, Node)>),
    /// A TOML datetime, kept as is.
    Datetime(toml::value::Datetime),
}

impl Node {
    pub fn from_toml(v: &toml::Value) -> Node {
        match v {
            toml::Value::Integer(i) => Node::Int(i128::from(*i)),
            toml::Value::Float(f) => Node::Float(*f),
            toml::Value::String(s) => Node::Str(s.clone()),
            toml::Value::Boolean(b) => Node::Bool(*b),
            toml::Value::Datetime(d) => Node::Datetime(*d),
            toml::Value::Array(a) => Node::Arr(a.iter().map(Node::from_toml).collect()),
            toml::Value::Table(t) => Node::Map(
                t.iter()
                    .map(|(k, v)| (k.clone(), Node::from_toml(v)))
                    .collect(),
            ),
        }
    }

    pub fn to_toml(&self) -> toml::Value {
        match self {
            Node::Int(i) => match i64::try_from(*i) {
                Ok(i) => toml::Value::Integer(i),
                Err(_) => toml::Value::Float(*i as f64),
            },
            Node::Float(f) => toml::Value::Float(*f),
            Node::Str(s) => toml::Value::String(s.clone()),
            Node::Bool(b) => toml::Value::Boolean(*b),
            Node::Datetime(d) => toml::Value::Datetime(*d),
            Node::Arr(a) => toml::Value::Array(a.iter().map(Node::to_toml).collect()),
            Node::Map(m) => {
                toml::Value::Table(m.iter().map(|(k, v)| (k.clone(), v.to_toml())).collect())
            }
        }
    }

    pub fn from_json(v: &serde_json::Value) -> Node {
        use serde_json::Value as J;
        match v {
            J::Null => Node::Str("<null>".into()),
            J::Bool(b) => Node::Bool(*b),
            J::Number(n) => match (n.as_i64(), n.as_u64()) {
                (Some(i), _) => Node::Int(i128::from(i)),
                (None, Some(u)) => Node::Int(i128::from(u)),
                _ => Node::Float(n.as_f64().unwrap_or(f64::NAN)),
            },
            J::String(s) => Node::Str(s.clone()),
            J::Array(a) => Node::Arr(a.iter().map(Node::from_json).collect()),
            J::Object(o) => Node::Map(
                o.iter()
                    .map(|(k, v)| (k.clone(), Node::from_json(v)))
                    .collect(),
            ),
        }
    }

    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value as J;
        match self {
            Node::Int(i) => match (i64::try_from(*i), u64::try_from(*i)) {
                (Ok(i), _) => J::from(i),
                (_, Ok(u)) => J::from(u),
                _ => J::from(*i as f64),
            },
            // serde_json writes a non-finite float as null.
            Node::Float(f) => J::from(*f),
            Node::Str(s) if s == "<null>" => J::Null,
            Node::Str(s) => J::String(s.clone()),
            Node::Bool(b) => J::Bool(*b),
            Node::Datetime(d) => J::String(d.to_string()),
            Node::Arr(a) => J::Array(a.iter().map(Node::to_json).collect()),
            Node::Map(m) => J::Object(m.iter().map(|(k, v)| (k.clone(), v.to_json())).collect()),
        }
    }
}

/// A TOML document as a tree; `None` when the text does not parse.
pub fn parse_toml(text: &str) -> Option<Node> {
    toml::from_str::<toml::Table>(text)
        .ok()
        .map(|t| Node::from_toml(&toml::Value::Table(t)))
}

/// The tree as TOML text; `None` when it has no TOML form (a non-table root, say).
pub fn write_toml(node: &Node) -> Option<String> {
    match node.to_toml() {
        toml::Value::Table(t) => toml::to_string(&t).ok(),
        _ => None,
    }
}

pub fn parse_json(bytes: &[u8]) -> Option<Node> {
    serde_json::from_slice::<serde_json::Value>(bytes)
        .ok()
        .map(|v| Node::from_json(&v))
}

pub fn write_json(node: &Node) -> Vec<u8> {
    serde_json::to_vec(&node.to_json()).expect("a JSON value serializes")
}

/// Where a node sits: map keys and array indices from the root.
#[derive(Debug, Clone, PartialEq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// Every node's path, parents before children, the root first.
pub fn paths(root: &Node) -> Vec<Vec<Step>> {
    let mut out = Vec::new();
    let mut stack = vec![Vec::new()];
    while let Some(path) = stack.pop() {
        let node = get(root, &path).expect("a listed path exists");
        match node {
            Node::Arr(a) => {
                for i in (0..a.len()).rev() {
                    stack.push(child(&path, Step::Index(i)));
                }
            }
            Node::Map(m) => {
                for (k, _) in m.iter().rev() {
                    stack.push(child(&path, Step::Key(k.clone())));
                }
            }
            _ => {}
        }
        out.push(path);
    }
    out
}

fn child(path: &[Step], step: Step) -> Vec<Step> {
    let mut p = path.to_vec();
    p.push(step);
    p
}

pub fn get<'a>(root: &'a Node, path: &[Step]) -> Option<&'a Node> {
    path.iter().try_fold(root, |node, step| match (node, step) {
        (Node::Arr(a), Step::Index(i)) => a.get(*i),
        (Node::Map(m), Step::Key(k)) => m.iter().find(|(key, _)| key == k).map(|(_, v)| v),
        _ => None,
    })
}

pub fn get_mut<'a>(root: &'a mut Node, path: &[Step]) -> Option<&'a mut Node> {
    path.iter().try_fold(root, |node, step| match (node, step) {
        (Node::Arr(a), Step::Index(i)) => a.get_mut(*i),
        (Node::Map(m), Step::Key(k)) => m.iter_mut().find(|(key, _)| key == k).map(|(_, v)| v),
        _ => None,
    })
}

/// Numbers that stress a loader or a simulation: zeros, signs, the ends of the f64 range,
/// huge integers, and NaN and infinities.
pub const EXTREMES: &[Node] = &[
    Node::Float(0.0),
    Node::Float(-0.0),
    Node::Float(-1.0),
    Node::Float(1e-300),
    Node::Float(1e308),
    Node::Float(-1e308),
    Node::Float(f64::MAX),
    Node::Float(f64::MIN_POSITIVE),
    Node::Float(f64::NAN),
    Node::Float(f64::INFINITY),
    Node::Float(f64::NEG_INFINITY),
    Node::Float(1e15),
    Node::Float(4294967296.0),
    Node::Int(0),
    Node::Int(-1),
    Node::Int(1),
    Node::Int(i64::MAX as i128),
    Node::Int(i64::MIN as i128),
    Node::Int(u64::MAX as i128),
    Node::Int(4294967296),
];

/// Factors for numbers moved far, but perhaps not far enough to be refused.
pub const FACTORS: &[f64] = &[1e-12, 1e-6, 1e-3, 1e3, 1e6, 1e12, -1.0, 0.5, 2.0];

/// Spellings spliced over a number token in the text: what a parsed tree cannot hold.
pub const SPELLINGS: &[&str] = &[
    "1e400",
    "-1e400",
    "1e-400",
    "99999999999999999999",
    "-9223372036854775809",
    "nan",
    "+nan",
    "-nan",
    "+inf",
    "-inf",
    "NaN",
    "Infinity",
    "0x7fffffffffffffff",
    "1_000_000",
    "-0",
    "0e0",
    "1e308",
    ".5",
    "5.",
    "\"1.0\"",
    "[]",
];

/// One change to a file.
#[derive(Debug, Clone)]
pub enum Mutation {
    /// A number set to `EXTREMES[which]`.
    Extreme { node: usize, which: usize },
    /// A number multiplied by `FACTORS[which]`.
    Scale { node: usize, which: usize },
    /// A map entry removed.
    DropKey { node: usize },
    /// A map entry's key renamed (a typo, a case change or another entry's name).
    RenameKey { node: usize, how: usize },
    /// An array element, or a map entry, repeated.
    Duplicate { node: usize },
    /// An array cut or grown: 0, 1, len - 1, len + 1 or 8 len elements.
    Resize { node: usize, how: usize },
    /// A node replaced by a value of another type.
    Retype { node: usize, how: usize },
    /// The `bit` of the byte at `at` (a fraction of the length) flipped.
    FlipByte { at: f64, bit: u8 },
    /// The file cut at `at`.
    Truncate { at: f64 },
    /// The `n`-th number token replaced by `SPELLINGS[which]`.
    Spell { n: usize, which: usize },
    /// One line written twice (a duplicate key, in TOML).
    DuplicateLine { at: f64 },
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
    let node = any::<usize>();
    prop_oneof![
        3 => (node, 0..EXTREMES.len()).prop_map(|(node, which)| Mutation::Extreme { node, which }),
        2 => (node, 0..FACTORS.len()).prop_map(|(node, which)| Mutation::Scale { node, which }),
        1 => node.prop_map(|node| Mutation::DropKey { node }),
        1 => (node, 0usize..4).prop_map(|(node, how)| Mutation::RenameKey { node, how }),
        1 => node.prop_map(|node| Mutation::Duplicate { node }),
        1 => (node, 0usize..5).prop_map(|(node, how)| Mutation::Resize { node, how }),
        1 => (node, 0usize..5).prop_map(|(node, how)| Mutation::Retype { node, how }),
        1 => (0.0..1.0f64, 0u8..8).prop_map(|(at, bit)| Mutation::FlipByte { at, bit }),
        1 => (0.0..1.0f64).prop_map(|at| Mutation::Truncate { at }),
        2 => (any::<usize>(), 0..SPELLINGS.len()).prop_map(|(n, which)| Mutation::Spell { n, which }),
        1 => (0.0..1.0f64).prop_map(|at| Mutation::DuplicateLine { at }),
    ]
}

/// The file format, for the tree mutations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Format {
    Toml,
    Json,
}

/// `original` with one mutation. `None` when the mutation does not apply (no node of the
/// kind it needs), or when the tree has no form in the format any more.
pub fn apply(original: &[u8], format: Format, m: &Mutation) -> Option<Vec<u8>> {
    match *m {
        Mutation::FlipByte { at, bit } => {
            let mut b = original.to_vec();
            let i = index_at(b.len(), at)?;
            b[i] ^= 1 << bit;
            Some(b)
        }
        Mutation::Truncate { at } => {
            let i = index_at(original.len(), at)?;
            Some(original[..i].to_vec())
        }
        Mutation::Spell { n, which } => {
            let text = std::str::from_utf8(original).ok()?;
            Some(spell(text, n, SPELLINGS[which])?.into_bytes())
        }
        Mutation::DuplicateLine { at } => {
            let text = std::str::from_utf8(original).ok()?;
            let lines: Vec<&str> = text.lines().collect();
            let i = index_at(lines.len(), at)?;
            let mut out: Vec<&str> = lines[..=i].to_vec();
            out.extend_from_slice(&lines[i..]);
            Some((out.join("\n") + "\n").into_bytes())
        }
        _ => {
            let mut tree = match format {
                Format::Toml => parse_toml(std::str::from_utf8(original).ok()?)?,
                Format::Json => parse_json(original)?,
            };
            mutate_tree(&mut tree, m)?;
            match format {
                Format::Toml => write_toml(&tree).map(String::into_bytes),
                Format::Json => Some(write_json(&tree)),
            }
        }
    }
}

fn index_at(len: usize, at: f64) -> Option<usize> {
    (len > 0).then(|| ((len as f64 * at) as usize).min(len - 1))
}

/// Replaces the `n`-th (mod count) number token after a `=` or `:` or in an array.
fn spell(text: &str, n: usize, value: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut starts = Vec::new();
    let mut in_comment = false;
    let mut in_string = false;
    for (i, &c) in bytes.iter().enumerate() {
        match c {
            b'\n' => in_comment = false,
            b'#' if !in_string => in_comment = true,
            b'"' if !in_comment => in_string = !in_string,
            _ => {}
        }
        let number_start = (c.is_ascii_digit() || c == b'-')
            && !in_comment
            && !in_string
            && i > 0
            && matches!(bytes[i - 1], b' ' | b'=' | b'[' | b',' | b':');
        if number_start {
            starts.push(i);
        }
    }
    let &start = starts.get(n % starts.len().max(1))?;
    let len = text[start..]
        .find(|c: char| !(c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+' | '_')))
        .unwrap_or(text.len() - start);
    Some(format!("{}{value}{}", &text[..start], &text[start + len..]))
}

/// Applies a tree mutation; `None` when no node fits it.
fn mutate_tree(root: &mut Node, m: &Mutation) -> Option<()> {
    let all = paths(root);
    let pick = |node: usize, fits: &dyn Fn(&Node, &[Step]) -> bool| -> Option<Vec<Step>> {
        let candidates: Vec<&Vec<Step>> = all
            .iter()
            .filter(|p| fits(get(root, p).expect("path exists"), p))
            .collect();
        (!candidates.is_empty()).then(|| candidates[node % candidates.len()].clone())
    };
    let is_number = |n: &Node, _: &[Step]| matches!(n, Node::Int(_) | Node::Float(_));
    let in_map = |_: &Node, p: &[Step]| matches!(p.last(), Some(Step::Key(_)));
    let not_root = |_: &Node, p: &[Step]| !p.is_empty();
    let is_array = |n: &Node, _: &[Step]| matches!(n, Node::Arr(_));
    let is_map = |n: &Node, p: &[Step]| matches!(n, Node::Map(_)) && !p.is_empty();
    match *m {
        Mutation::Extreme { node, which } => {
            let p = pick(node, &is_number)?;
            *get_mut(root, &p)? = EXTREMES[which].clone();
        }
        Mutation::Scale { node, which } => {
            let p = pick(node, &is_number)?;
            let n = get_mut(root, &p)?;
            let v = match n {
                Node::Int(i) => *i as f64,
                Node::Float(f) => *f,
                _ => return None,
            };
            *n = Node::Float(v * FACTORS[which]);
        }
        Mutation::DropKey { node } => {
            let p = pick(node, &in_map)?;
            remove(root, &p)?;
        }
        Mutation::RenameKey { node, how } => {
            let p = pick(node, &in_map)?;
            let (parent, Step::Key(key)) = (&p[..p.len() - 1], p.last()?.clone()) else {
                return None;
            };
            let Node::Map(entries) = get_mut(root, parent)? else {
                return None;
            };
            let sibling = entries
                .iter()
                .map(|(k, _)| k.clone())
                .find(|k| *k != key)
                .unwrap_or_else(|| "x".into());
            let new = match how {
                0 => format!("{key}_typo"),
                1 => key.to_uppercase(),
                2 => key
                    .trim_end_matches(|c: char| c != '_')
                    .trim_end_matches('_')
                    .to_string(),
                _ => sibling,
            };
            let entry = entries.iter_mut().find(|(k, _)| *k == key)?;
            entry.0 = new;
            // Two entries of one name have no TOML form: keep the later one, as a parser of
            // a file with a duplicated key would not, so the loader sees one of them.
            dedup_keys(entries);
        }
        Mutation::Duplicate { node } => {
            let p = pick(node, &not_root)?;
            let value = get(root, &p)?.clone();
            let (parent, last) = (&p[..p.len() - 1], p.last()?.clone());
            match (get_mut(root, parent)?, last) {
                (Node::Arr(a), Step::Index(i)) => a.insert(i, value),
                (Node::Map(entries), Step::Key(k)) => {
                    entries.push((format!("{k}_copy"), value));
                }
                _ => return None,
            }
        }
        Mutation::Resize { node, how } => {
            let p = pick(node, &is_array)?;
            let Node::Arr(a) = get_mut(root, &p)? else {
                return None;
            };
            let len = a.len();
            let target = match how {
                0 => 0,
                1 => 1,
                2 => len.saturating_sub(1),
                3 => len + 1,
                _ => (8 * len).max(2),
            };
            if target <= len {
                a.truncate(target);
            } else {
                let fill = a.last().cloned().unwrap_or(Node::Float(1.0));
                a.resize(target, fill);
            }
        }
        Mutation::Retype { node, how } => {
            let p = pick(node, &not_root)?;
            let p = if how == 4 {
                // remove a whole table
                pick(node, &is_map)?
            } else {
                p
            };
            if how == 4 {
                remove(root, &p)?;
            } else {
                *get_mut(root, &p)? = match how {
                    0 => Node::Str("x".into()),
                    1 => Node::Bool(true),
                    2 => Node::Arr(Vec::new()),
                    _ => Node::Map(Vec::new()),
                };
            }
        }
        Mutation::FlipByte { .. }
        | Mutation::Truncate { .. }
        | Mutation::Spell { .. }
        | Mutation::DuplicateLine { .. } => return None,
    }
    Some(())
}

fn remove(root: &mut Node, path: &[Step]) -> Option<()> {
    let (parent, last) = (&path[..path.len().checked_sub(1)?], path.last()?);
    match (get_mut(root, parent)?, last) {
        (Node::Map(entries), Step::Key(k)) => entries.retain(|(key, _)| key != k),
        (Node::Arr(a), Step::Index(i)) => {
            a.remove(*i);
        }
        _ => return None,
    }
    Some(())
}

fn dedup_keys(entries: &mut Vec<(String, Node)>) {
    let mut seen = std::collections::HashSet::new();
    let mut i = entries.len();
    while i > 0 {
        i -= 1;
        if !seen.insert(entries[i].0.clone()) {
            entries.remove(i);
        }
    }
}

/// How a bounded run of the binary ended.
#[derive(Debug)]
pub struct Run {
    /// `None` when the run was killed at its time limit.
    pub status: Option<ExitStatus>,
    pub stdout: String,
    pub stderr: String,
    pub elapsed: Duration,
}

impl Run {
    pub fn code(&self) -> Option<i32> {
        self.status.and_then(|s| s.code())
    }
    pub fn panicked(&self) -> bool {
        self.code() == Some(101) || self.stderr.contains("panicked")
    }
}

/// Runs `servopt args` in `dir`, killing it after `limit`. Output goes to files in `dir`, so
/// a chatty run cannot block on a full pipe.
pub fn servopt(dir: &Path, args: &[String], limit: Duration) -> Run {
    let out_path = dir.join("fuzz-stdout.txt");
    let err_path = dir.join("fuzz-stderr.txt");
    let out = File::create(&out_path).expect("creates the stdout file");
    let err = File::create(&err_path).expect("creates the stderr file");
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err)
        .spawn()
        .expect("starts the binary");
    let status = loop {
        if let Some(status) = child.try_wait().expect("waits on the binary") {
            break Some(status);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let read =
        |p: &Path| String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default()).into_owned();
    Run {
        status,
        stdout: read(&out_path),
        stderr: read(&err_path),
        elapsed: start.elapsed(),
    }
}
