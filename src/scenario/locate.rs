//! Key paths and source positions: the one mechanism behind every error location.
//!
//! The TOML parser reports byte spans; validation after parsing reports key paths such as
//! `robot.links[3].mass_kg`. A second, spanned parse of the same text
//! ([`toml::de::DeTable`]) maps either one to the other, so every issue carries both.

use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

use super::error::Issue;

/// Key path used when nothing more specific applies (e.g. an empty file).
const DOCUMENT: &str = "<document>";

/// A problem found after parsing, known by key path only.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Pending {
    pub key: String,
    pub message: String,
}

/// A source text and the name it is reported under.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Source<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl Source<'_> {
    /// Locate validation problems by their key paths.
    pub fn issues(&self, pending: Vec<Pending>) -> Vec<Issue> {
        let (root, _) = DeTable::parse_recoverable(self.text);
        let root = as_value(root);
        pending
            .into_iter()
            .map(|p| {
                let offset = span_of_key(&root, &p.key).map_or(0, |s| s.start);
                self.issue(p.key, offset, p.message)
            })
            .collect()
    }

    /// Locate a parser error (syntax, unknown key, wrong type) by its span.
    pub fn parse_issue(&self, err: &toml::de::Error) -> Issue {
        let offset = err.span().map_or(0, |s| s.start);
        let (root, _) = DeTable::parse_recoverable(self.text);
        let key = key_at(&as_value(root), offset);
        self.issue(key, offset, err.message().to_string())
    }

    fn issue(&self, key: String, offset: usize, message: String) -> Issue {
        let (line, column) = line_col(self.text, offset);
        // A quoted empty key (`"" = 1`) is legal TOML but makes an empty path.
        let key = if key.is_empty() {
            DOCUMENT.to_string()
        } else {
            key
        };
        Issue {
            file: self.file.to_string(),
            key,
            line,
            column,
            message,
        }
    }
}

fn as_value(table: Spanned<DeTable<'_>>) -> Spanned<DeValue<'_>> {
    let span = table.span();
    Spanned::new(span, DeValue::Table(table.into_inner()))
}

/// 1-based line and character column of a byte offset (clamped to the text).
pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut end = offset.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

#[derive(Debug, PartialEq, Eq)]
enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

/// Split `robot.links[3].mass_kg` into `robot`, `links`, `3`, `mass_kg`.
fn segments(path: &str) -> Vec<Segment<'_>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let mut pieces = part.split('[');
        if let Some(name) = pieces.next().filter(|n| !n.is_empty()) {
            out.push(Segment::Key(name));
        }
        for index in pieces {
            match index.trim_end_matches(']').parse() {
                Ok(i) => out.push(Segment::Index(i)),
                Err(_) => return out,
            }
        }
    }
    out
}

/// Span of the value at `path`, or of the deepest existing node on the way to it
/// (a missing optional key is reported at its table).
fn span_of_key(root: &Spanned<DeValue<'_>>, path: &str) -> Option<Range<usize>> {
    let mut node = root;
    let mut best = None;
    for segment in segments(path) {
        let next = match (segment, node.get_ref()) {
            (Segment::Key(k), DeValue::Table(t)) => t.get(k),
            (Segment::Index(i), DeValue::Array(a)) => a.get(i),
            _ => None,
        };
        match next {
            Some(n) => node = n,
            None => break,
        }
        if !node.span().is_empty() {
            best = Some(node.span());
        }
    }
    best
}

/// A node of the spanned tree, flattened: its key path and the spans that belong to it.
struct Entry {
    path: String,
    spans: Vec<Range<usize>>,
}

fn flatten(node: &Spanned<DeValue<'_>>, path: &str, out: &mut Vec<Entry>) {
    match node.get_ref() {
        DeValue::Table(table) => {
            for (key, value) in table.iter() {
                let child = join(path, key.get_ref());
                out.push(Entry {
                    path: child.clone(),
                    spans: vec![key.span(), value.span()],
                });
                flatten(value, &child, out);
            }
        }
        DeValue::Array(array) => {
            for (i, value) in array.iter().enumerate() {
                let child = format!("{path}[{i}]");
                out.push(Entry {
                    path: child.clone(),
                    spans: vec![value.span()],
                });
                flatten(value, &child, out);
            }
        }
        _ => {}
    }
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// The most specific key path whose key or value covers `offset`; failing that, the
/// closest one that starts before it.
fn key_at(root: &Spanned<DeValue<'_>>, offset: usize) -> String {
    let mut entries = Vec::new();
    flatten(root, "", &mut entries);
    let covering = entries
        .iter()
        .filter(|e| e.spans.iter().any(|s| s.start <= offset && offset <= s.end))
        .max_by_key(|e| e.path.len());
    let preceding = || {
        entries
            .iter()
            .filter_map(|e| {
                e.spans
                    .iter()
                    .map(|s| s.start)
                    .filter(|&s| s <= offset)
                    .max()
                    .map(|s| (s, e))
            })
            .max_by_key(|(start, e)| (*start, e.path.len()))
            .map(|(_, e)| e)
    };
    covering
        .or_else(preceding)
        .map_or_else(String::new, |e| e.path.clone())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str =
        "[a]\nx = 1\n\n[[a.links]]\nname = \"b\"\n\n[[a.links]]\nm = [[1.0, 2.0], [3.0, 4.0]]\n";

    fn root() -> Spanned<DeValue<'static>> {
        as_value(DeTable::parse(TEXT).expect("test text parses"))
    }

    #[test]
    fn splits_key_paths() {
        use Segment::*;
        assert_eq!(
            segments("a.links[1].m[0][1]"),
            vec![
                Key("a"),
                Key("links"),
                Index(1),
                Key("m"),
                Index(0),
                Index(1)
            ]
        );
    }

    #[test]
    fn finds_nested_values() {
        let span = span_of_key(&root(), "a.links[1].m[1][0]").expect("present");
        assert_eq!(&TEXT[span.clone()], "3.0");
        assert_eq!(line_col(TEXT, span.start), (8, 19));
    }

    #[test]
    fn missing_key_falls_back_to_its_table() {
        let span = span_of_key(&root(), "a.links[0].mass_kg").expect("table present");
        assert_eq!(&TEXT[span], "[[a.links]]");
    }

    #[test]
    fn maps_offsets_back_to_keys() {
        let offset = TEXT.find("\"b\"").expect("present");
        assert_eq!(key_at(&root(), offset), "a.links[0].name");
        assert_eq!(
            key_at(&root(), TEXT.find("4.0").expect("present")),
            "a.links[1].m[1][1]"
        );
    }

    #[test]
    fn columns_count_characters() {
        assert_eq!(line_col("é = 1\nab", 8), (2, 2));
        assert_eq!(line_col("ab", 99), (1, 3));
    }
}
