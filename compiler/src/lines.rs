//! Line and column of byte offsets, from one index of line starts built once
//! per file (so locating every primitive of a file is linear, not quadratic).

/// The byte offsets where each line of a source starts.
#[derive(Clone, Debug)]
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    /// Indexes `source`: one pass over its bytes.
    pub fn new(source: &str) -> LineIndex {
        let mut starts = vec![0];
        starts.extend(
            source
                .bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        LineIndex { starts }
    }

    /// The 1-based line of a byte offset (clamped to the source).
    pub fn line(&self, offset: usize) -> usize {
        self.starts.partition_point(|s| *s <= offset)
    }

    /// The number of lines (one more than the number of `\n`).
    pub fn count(&self) -> usize {
        self.starts.len()
    }

    /// The byte offset where 1-based `line` starts (`line` at most [`Self::count`]).
    pub fn start(&self, line: usize) -> usize {
        self.starts[line - 1]
    }

    /// The 1-based line and column (in characters) of a byte offset in
    /// `source`, the text this index was built from.
    pub fn line_column(&self, source: &str, offset: usize) -> (usize, usize) {
        let offset = offset.min(source.len());
        let line = self.line(offset);
        let start = self.starts[line - 1];
        let column = source
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        (line, column + 1)
    }
}

/// The 1-based line of a byte offset.
pub fn line_of(source: &str, offset: usize) -> usize {
    source.as_bytes()[..offset.min(source.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1
}

/// The 1-based line and column (in characters) of a byte offset, for a single
/// lookup; build a [`LineIndex`] for many.
pub fn line_column(source: &str, offset: usize) -> (usize, usize) {
    LineIndex::new(source).line_column(source, offset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_columns_count_characters_from_one() {
        let s = "ab\nçd\n\nx";
        let idx = LineIndex::new(s);
        assert_eq!(idx.line_column(s, 0), (1, 1));
        assert_eq!(idx.line_column(s, 2), (1, 3));
        assert_eq!(idx.line_column(s, 3), (2, 1));
        // `ç` is two bytes, one column.
        assert_eq!(idx.line_column(s, 5), (2, 2));
        assert_eq!(idx.line_column(s, 7), (3, 1));
        assert_eq!(idx.line_column(s, 8), (4, 1));
        assert_eq!(idx.line_column(s, 100), (4, 2));
        for offset in 0..=s.len() {
            assert_eq!(idx.line(offset), line_of(s, offset), "offset {offset}");
        }
    }
}
