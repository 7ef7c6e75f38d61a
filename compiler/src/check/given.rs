//! What one statement was given: each property's spans and resolved value.
//! The checker's rules read it; building the statement's node then takes
//! every entry out (`take_*`), so a property that no node holds is left
//! behind and caught (`Given::is_empty`).

use imp_grammar::ast::Span;
use imp_runtime::program::{self, Matrix};

use crate::eval::{PathVal, Val};
use crate::tree::Each;

/// The resolved value of one property.
#[derive(Clone, Debug)]
pub(crate) enum Got {
    /// An evaluated constant (or, for a field, the symbolic type).
    Val(Val),
    /// No value: a flag, or a value whose error is already reported.
    Nothing,
    Str(String),
    Bool(bool),
    /// The name of something declared elsewhere (an invader).
    Name(String),
    Group(Given),
    /// A field expression over the end-point's state, one tree per
    /// task-space component (not yet simplified).
    Field(Vec<program::Expr>),
}

/// One property as given.
#[derive(Clone, Debug)]
pub(crate) struct Entry {
    /// The property's name (or the statement's value, for `""`).
    pub span: Span,
    /// Its value, or its name when it has none.
    pub value_span: Span,
    pub got: Got,
}

impl Entry {
    pub fn val(&self) -> Option<&Val> {
        match &self.got {
            Got::Val(v) => Some(v),
            _ => None,
        }
    }
}

/// The properties given on one statement, by name: a handful, so a vector
/// searched in order beats a hash map (one allocation per statement, not two).
#[derive(Clone, Debug, Default)]
pub(crate) struct Given(Vec<(&'static str, Entry)>);

impl Given {
    pub fn new() -> Given {
        Given(Vec::new())
    }

    pub fn get(&self, name: &str) -> Option<&Entry> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }

    pub fn contains_key(&self, name: &str) -> bool {
        self.0.iter().any(|(n, _)| *n == name)
    }

    pub fn insert(&mut self, name: &'static str, value: Entry) {
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some(slot) => slot.1 = value,
            None => self.0.push((name, value)),
        }
    }

    pub fn extend(&mut self, other: Given) {
        for (name, value) in other.0 {
            self.insert(name, value);
        }
    }

    /// The names still given (none once a node has taken everything).
    pub fn names(&self) -> Vec<&'static str> {
        self.0.iter().map(|(n, _)| *n).collect()
    }

    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Takes a property out.
    pub fn take(&mut self, name: &str) -> Option<Entry> {
        let i = self.0.iter().position(|(n, _)| *n == name)?;
        Some(self.0.remove(i).1)
    }

    fn take_val(&mut self, name: &str) -> Option<Val> {
        match self.take(name)?.got {
            Got::Val(v) => Some(v),
            _ => None,
        }
    }

    /// A flag: whether it was written.
    pub fn take_flag(&mut self, name: &str) -> bool {
        self.take(name).is_some()
    }

    /// A scalar, SI.
    pub fn take_num(&mut self, name: &str) -> Option<f64> {
        match self.take_val(name)? {
            Val::Num(q) => Some(q.value),
            _ => None,
        }
    }

    /// A scalar and the span of its value.
    pub fn take_num_at(&mut self, name: &str) -> Option<(f64, Span)> {
        let span = self.get(name)?.value_span;
        Some((self.take_num(name)?, span))
    }

    /// A vector, SI.
    pub fn take_vector(&mut self, name: &str) -> Option<Vec<f64>> {
        match self.take_val(name)? {
            Val::Vector(c) => Some(c.iter().map(|q| q.value).collect()),
            _ => None,
        }
    }

    /// A vector and the span of its value.
    pub fn take_vector_at(&mut self, name: &str) -> Option<(Vec<f64>, Span)> {
        let span = self.get(name)?.value_span;
        Some((self.take_vector(name)?, span))
    }

    /// `(min, max)`.
    pub fn take_pair(&mut self, name: &str) -> Option<(f64, f64)> {
        match self.take_vector(name)?.as_slice() {
            [a, b] => Some((*a, *b)),
            _ => None,
        }
    }

    /// A scalar for every axis or joint, or a vector of one each.
    pub fn take_each(&mut self, name: &str) -> Option<Each> {
        match self.take_val(name)? {
            Val::Num(q) => Some(Each::All(q.value)),
            Val::Vector(c) => Some(Each::Each(c.iter().map(|q| q.value).collect())),
            _ => None,
        }
    }

    /// A gain as a full `n`×`n` matrix: a scalar is k·1, a vector the diagonal.
    pub fn take_gain(&mut self, name: &str, n: usize) -> Option<Matrix> {
        Some(match self.take_val(name)? {
            Val::Num(q) => diagonal(&vec![q.value; n]),
            Val::Vector(c) => diagonal(&c.iter().map(|q| q.value).collect::<Vec<_>>()),
            Val::Matrix(rows) => rows
                .iter()
                .map(|r| r.iter().map(|q| q.value).collect())
                .collect(),
            _ => return None,
        })
    }

    /// A path, as the runtime moves along it.
    pub fn take_path(&mut self, name: &str) -> Option<program::Path> {
        Some(match self.take_val(name)? {
            Val::Path(PathVal::Line(from, to)) => program::Path::Line { from, to },
            Val::Path(PathVal::Polyline(points)) => program::Path::Polyline { points },
            Val::Path(PathVal::Spline(points)) => program::Path::Spline { points },
            Val::Path(PathVal::Circle { center, radius }) => {
                program::Path::Circle { center, radius }
            }
            _ => return None,
        })
    }

    pub fn take_str(&mut self, name: &str) -> Option<String> {
        match self.take(name)?.got {
            Got::Str(s) => Some(s),
            _ => None,
        }
    }

    pub fn take_bool(&mut self, name: &str) -> Option<bool> {
        match self.take(name)?.got {
            Got::Bool(b) => Some(b),
            _ => None,
        }
    }

    pub fn take_name(&mut self, name: &str) -> Option<String> {
        match self.take(name)?.got {
            Got::Name(s) => Some(s),
            _ => None,
        }
    }

    pub fn take_group(&mut self, name: &str) -> Option<Given> {
        match self.take(name)?.got {
            Got::Group(g) => Some(g),
            _ => None,
        }
    }

    pub fn take_field(&mut self, name: &str) -> Option<Vec<program::Expr>> {
        match self.take(name)?.got {
            Got::Field(f) => Some(f),
            _ => None,
        }
    }
}

impl<'a> IntoIterator for &'a Given {
    type Item = &'a (&'static str, Entry);
    type IntoIter = std::slice::Iter<'a, (&'static str, Entry)>;

    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl std::ops::Index<&str> for Given {
    type Output = Entry;

    fn index(&self, name: &str) -> &Self::Output {
        self.get(name)
            .expect("a property looked up by index is present")
    }
}

/// A diagonal matrix.
fn diagonal(d: &[f64]) -> Matrix {
    (0..d.len())
        .map(|i| {
            (0..d.len())
                .map(|j| if i == j { d[i] } else { 0.0 })
                .collect()
        })
        .collect()
}
