//! Byte offsets to 1-based `line:column` positions, and short source excerpts for messages.
//!
//! Lines are separated by `\n` (a `\r` before it is part of the line's end and never counted
//! as a column of interest); columns count Unicode scalar values, so a value after a
//! multi-byte character is still reported at the column an editor shows.

use std::ops::Range;

/// The start offsets of all lines of a text, for `O(log n)` offset to position lookups.
#[derive(Clone, Debug)]
pub(crate) struct LineIndex<'a> {
    text: &'a str,
    starts: Vec<usize>,
}

impl<'a> LineIndex<'a> {
    /// Indexes `text`.
    pub(crate) fn new(text: &'a str) -> LineIndex<'a> {
        let mut starts = vec![0];
        starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        LineIndex { text, starts }
    }

    /// The 1-based `(line, column)` of byte `offset`. Offsets past the end map to the end of
    /// the text; an offset inside a multi-byte character maps to that character. A byte-order
    /// mark at the start of the text takes no column.
    pub(crate) fn position(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        // `starts[0] == 0 <= offset`, so the partition point is at least 1.
        let line = self.starts.partition_point(|&s| s <= offset);
        let start = self.starts[line - 1];
        let column = self
            .text
            .get(start..)
            .unwrap_or("")
            .char_indices()
            .take_while(|&(i, _)| start + i < offset)
            .filter(|&(i, c)| !(start + i == 0 && c == '\u{feff}'))
            .count();
        (line, column + 1)
    }

    /// The source text of `span`, shortened to at most `max` characters (with `…`) and with
    /// line breaks shown as `\n`. The span is clipped to the text; a span that does not fall
    /// on character boundaries gives `""`.
    pub(crate) fn excerpt(&self, span: &Range<usize>, max: usize) -> String {
        let end = span.end.min(self.text.len());
        let raw = self.text.get(span.start.min(end)..end).unwrap_or("");
        let mut out = String::new();
        for (n, c) in raw.chars().enumerate() {
            if n == max {
                out.push('…');
                break;
            }
            match c {
                '\n' => out.push_str("\\n"),
                '\r' => out.push_str("\\r"),
                '\t' => out.push(' '),
                c if c.is_control() => out.push('?'),
                c => out.push(c),
            }
        }
        out
    }

    /// What the text holds at `offset`, for "found ..." in syntax errors: a quoted character,
    /// "a line break" or "the end of the file".
    pub(crate) fn describe_at(&self, offset: usize) -> String {
        match self.text.get(offset..).and_then(|s| s.chars().next()) {
            None => "the end of the file".to_string(),
            Some('\n') | Some('\r') => "a line break".to_string(),
            Some(c) if c.is_control() => format!("the control character U+{:04X}", c as u32),
            Some('`') => "'`'".to_string(),
            Some(c) => format!("`{c}`"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_line_and_column_are_one() {
        let idx = LineIndex::new("abc\ndef\n");
        assert_eq!(idx.position(0), (1, 1));
        assert_eq!(idx.position(2), (1, 3));
    }

    #[test]
    fn newline_belongs_to_its_line_and_next_line_starts_at_one() {
        let idx = LineIndex::new("abc\ndef\n");
        assert_eq!(idx.position(3), (1, 4));
        assert_eq!(idx.position(4), (2, 1));
        assert_eq!(idx.position(6), (2, 3));
        assert_eq!(idx.position(8), (3, 1));
    }

    #[test]
    fn offsets_past_the_end_are_clamped() {
        let idx = LineIndex::new("ab\nc");
        assert_eq!(idx.position(100), (2, 2));
        assert_eq!(LineIndex::new("").position(5), (1, 1));
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        // "é" is two bytes; `x` is the third character of line 2.
        let text = "a\né = x";
        let idx = LineIndex::new(text);
        let x = text.find('x').unwrap();
        assert_eq!(idx.position(x), (2, 5));
    }

    #[test]
    fn byte_order_mark_takes_no_column() {
        let text = "\u{feff}name = 1";
        let idx = LineIndex::new(text);
        assert_eq!(idx.position(0), (1, 1));
        assert_eq!(idx.position(text.find('n').unwrap()), (1, 1));
        assert_eq!(idx.position(text.find('1').unwrap()), (1, 8));
    }

    #[test]
    fn crlf_lines() {
        let text = "a = 1\r\nb = 2\r\n";
        let idx = LineIndex::new(text);
        assert_eq!(idx.position(text.find('b').unwrap()), (2, 1));
        assert_eq!(idx.position(text.find('2').unwrap()), (2, 5));
    }

    #[test]
    fn value_on_line_seven() {
        let text = "1\n2\n3\n4\n5\n6\n  density = -1.0\n";
        let idx = LineIndex::new(text);
        assert_eq!(idx.position(text.find("-1.0").unwrap()), (7, 13));
    }

    #[test]
    fn excerpt_is_shortened_and_escaped() {
        let idx = LineIndex::new("ab\ncdefgh");
        assert_eq!(idx.excerpt(&(0..9), 4), "ab\\nc…");
        assert_eq!(idx.excerpt(&(0..2), 4), "ab");
        assert_eq!(idx.excerpt(&(5..100), 4), "efgh");
        assert_eq!(LineIndex::new("é").excerpt(&(1..2), 4), "");
    }

    #[test]
    fn describe_at_end_and_break() {
        let idx = LineIndex::new("a\n");
        assert_eq!(idx.describe_at(0), "`a`");
        assert_eq!(idx.describe_at(1), "a line break");
        assert_eq!(idx.describe_at(2), "the end of the file");
    }
}
