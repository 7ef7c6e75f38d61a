//! Differential test of the two parsers: `imp_grammar::fast::parse` must agree
//! exactly with the pest grammar (`imp_grammar::parse_reference`), spans
//! included, on generated valid programs, on random mutations of them, on
//! every `.imp` file in the repository and on the fuzz corpus.
//!
//! Agreement means: both accept with equal ASTs, or the fast parser gives up
//! and pest rejects (the fast parser may give up on nesting deeper than
//! `fast::MAX_DEPTH`, where pest decides alone). `parse` must also return
//! exactly what the reference returns, errors included.

use std::path::{Path, PathBuf};

use imp_grammar::fast::{self, Fallback};
use proptest::prelude::*;

/// What `check` saw, for the corpus tests' counts.
#[derive(Debug, PartialEq)]
enum Outcome {
    BothAccept,
    BothReject,
    TooDeep,
}

/// Asserts that the fast path and the pest grammar agree on `source`.
fn check(source: &str) -> Outcome {
    let reference = imp_grammar::parse_reference(source);
    let public = imp_grammar::parse(source);
    assert_eq!(
        format!("{public:?}"),
        format!("{reference:?}"),
        "`parse` differs from the reference on {source:?}"
    );
    match (fast::parse(source), &reference) {
        (Ok(fast), Ok(reference)) => {
            assert_eq!(&fast, reference, "the ASTs differ on {source:?}");
            Outcome::BothAccept
        }
        (Ok(fast), Err(error)) => {
            panic!("fast accepts what pest rejects ({error}) on {source:?}: {fast:?}")
        }
        (Err(Fallback::Rejected), Ok(_)) => {
            panic!("fast rejects what pest accepts on {source:?}")
        }
        (Err(Fallback::Rejected), Err(_)) => Outcome::BothReject,
        (Err(Fallback::TooDeep), _) => Outcome::TooDeep,
    }
}

// ---------------------------------------------------------------- generator

/// splitmix64: a small deterministic generator driven by proptest's seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    fn chance(&mut self, percent: usize) -> bool {
        self.below(100) < percent
    }

    fn pick<'a>(&mut self, options: &[&'a str]) -> &'a str {
        options[self.below(options.len())]
    }
}

/// User names (never reserved; some look like keywords or units on purpose).
const NAMES: &[&str] = &[
    "arm", "seat", "home", "p", "x1", "_tmp", "v0", "goal", "pose_2", "forces", "format", "phased",
    "used", "linker", "mass2", "Nm", "min", "kgs", "x", "k", "m2",
];
/// Property names: reserved words, so they never merge into the value before them.
const PROPERTIES: &[&str] = &[
    "at",
    "stiffness",
    "damping",
    "radius",
    "height",
    "core",
    "mass",
    "length",
    "sphere",
    "tolerance",
    "margin",
    "normal",
    "to",
    "from",
    "over",
    "through",
    "range",
    "weight",
    "error",
    "joints",
    "q",
    "qd",
    "tip",
    "box",
    "period",
    "strength",
    "noise",
    "seed",
    "dt",
    "start",
];
const NAMED_HEADS: &[&str] = &[
    "link",
    "valley",
    "hill",
    "damper",
    "spring",
    "field",
    "force",
    "posture",
    "barrier",
    "wall",
    "invader",
    "workpiece",
];
const PLAIN_HEADS: &[&str] = &[
    "gravity",
    "limit",
    "inertia",
    "friction",
    "sensing",
    "workspace",
    "manipulation",
    "admittance",
    "reference",
    "path",
    "model",
    "joint",
    "power",
    "custom",
    "robot",
    "for",
    "phased",
];
const UNIT_WORDS: &[&str] = &[
    "m", "mm", "cm", "km", "um", "µm", "nm", "s", "ms", "us", "kg", "g", "N", "kN", "mN", "J", "W",
    "Hz", "kHz", "Pa", "kPa", "MPa", "GPa", "rad", "mrad", "deg",
];
const FUNCTIONS: &[&str] = &["sqrt", "line", "circle", "f", "bump", "abs", "g2"];

struct Gen {
    rng: Rng,
    out: String,
    depth: usize,
}

impl Gen {
    fn push(&mut self, s: &str) {
        self.out.push_str(s);
    }

    /// Optional spaces or a tab between tokens on one line.
    fn space(&mut self) {
        match self.rng.below(10) {
            0 => {}
            1 => self.push("  "),
            2 => self.push("\t"),
            _ => self.push(" "),
        }
    }

    /// A mandatory separation between tokens on one line.
    fn gap(&mut self) {
        match self.rng.below(8) {
            0 => self.push("  "),
            1 => self.push("\t"),
            _ => self.push(" "),
        }
    }

    /// A line break, sometimes after a comment, sometimes CRLF.
    fn newline(&mut self) {
        match self.rng.below(12) {
            0 => self.push(" // note \"q\" //x\n"),
            1 => self.push("\r\n"),
            2 => self.push("//\n"),
            _ => self.push("\n"),
        }
    }

    /// Where a bracket allows line breaks: nothing, a space or line breaks.
    fn bnl(&mut self) {
        match self.rng.below(10) {
            0 => {
                self.newline();
                self.push("    ");
            }
            1 => {
                self.newline();
                self.newline();
            }
            2 => self.push(" "),
            _ => {}
        }
    }

    fn name(&mut self) {
        let name = self.rng.pick(NAMES);
        self.push(name);
    }

    fn number(&mut self) {
        let n = self.rng.below(1000);
        let text = match self.rng.below(9) {
            0 => format!("{n}.5"),
            1 => format!(".{n}"),
            2 => format!("{n}."),
            3 => format!("{n}e3"),
            4 => format!("{n}.25E-2"),
            5 => format!("{n}e+1"),
            6 => "0".to_string(),
            _ => n.to_string(),
        };
        self.push(&text);
    }

    fn unit(&mut self) {
        let terms = 1 + self.rng.below(3);
        for i in 0..terms {
            if i > 0 {
                let op = self.rng.pick(&["*", "/"]);
                self.push(op);
            }
            if self.rng.chance(8) {
                self.push("%");
                continue;
            }
            let word = self.rng.pick(UNIT_WORDS);
            self.push(word);
            match self.rng.below(8) {
                0 => self.push("^2"),
                1 => self.push("^-1"),
                2 => self.push("^3"),
                _ => {}
            }
        }
    }

    fn maybe_unit(&mut self) {
        if self.rng.chance(50) {
            if self.rng.chance(80) {
                self.space();
            }
            self.unit();
        }
    }

    /// A comma-separated list inside brackets, line breaks allowed where the
    /// grammar allows them.
    fn list(&mut self, open: &str, close: &str, count: usize, mut element: impl FnMut(&mut Gen)) {
        self.push(open);
        self.bnl();
        for i in 0..count {
            if i > 0 {
                self.bnl();
                self.push(",");
                self.bnl();
                self.space();
            }
            element(self);
        }
        if count > 0 && self.rng.chance(15) {
            self.push(",");
        }
        self.bnl();
        self.push(close);
    }

    fn primary(&mut self) {
        let deep = self.depth > 3;
        self.depth += 1;
        match if deep {
            self.rng.below(2)
        } else {
            self.rng.below(9)
        } {
            0 => {
                self.number();
                self.maybe_unit();
            }
            1 => self.name(),
            2 => {
                let f = self.rng.pick(FUNCTIONS);
                self.push(f);
                let n = self.rng.below(4);
                self.list("(", ")", n, Gen::expr);
            }
            3 | 4 => {
                let n = 1 + self.rng.below(3);
                self.list("(", ")", n, Gen::expr);
                self.maybe_unit();
            }
            5 => {
                let rows = 1 + self.rng.below(3);
                let cols = 1 + self.rng.below(3);
                self.list("[", "]", rows, |g| g.list("[", "]", cols, Gen::expr));
                self.maybe_unit();
            }
            _ => {
                self.number();
                self.space();
                self.unit();
            }
        }
        self.depth -= 1;
    }

    fn operand(&mut self) {
        while self.rng.chance(10) {
            let op = self.rng.pick(&["-", "+"]);
            self.push(op);
            self.space();
        }
        self.primary();
    }

    fn expr(&mut self) {
        self.operand();
        let ops = if self.depth > 3 { 0 } else { self.rng.below(4) };
        for _ in 0..ops {
            let op = self.rng.pick(&["+", "-", "*", "/", "^"]);
            // A `^` right after a unit would be read as the unit's power.
            if op == "^" {
                self.gap();
            } else {
                self.space();
            }
            self.push(op);
            self.space();
            self.operand();
        }
    }

    fn string(&mut self) {
        let s = self.rng.pick(&[
            "\"robots/arm.urdf\"",
            "\"\"",
            "\"a \\\"b\\\" \\\\ \\n\\t\"",
            "\"// not a comment\"",
            "\"µ ü\"",
        ]);
        self.push(s);
    }

    /// `value` (not a bare word: a property name would follow).
    fn value(&mut self) {
        match self.rng.below(12) {
            0 => self.string(),
            1 => {
                let b = self.rng.pick(&["on", "off", "true", "false"]);
                self.push(b);
            }
            2 if self.depth < 3 => {
                self.depth += 1;
                let n = 1 + self.rng.below(3);
                self.list("(", ")", n, |g| {
                    let p = g.rng.pick(PROPERTIES);
                    g.push(p);
                    g.gap();
                    g.value();
                });
                self.depth -= 1;
            }
            _ => self.expr(),
        }
    }

    fn clauses(&mut self) {
        for _ in 0..self.rng.below(4) {
            if self.rng.chance(30) {
                self.space();
                self.push(",");
            }
            self.gap();
            let p = self.rng.pick(PROPERTIES);
            self.push(p);
            if self.rng.chance(75) {
                self.gap();
                self.value();
            }
        }
    }

    fn statement(&mut self) {
        if self.rng.chance(60) {
            let head = self.rng.pick(NAMED_HEADS);
            self.push(head);
            self.gap();
            self.name();
        } else {
            let head = self.rng.pick(PLAIN_HEADS);
            self.push(head);
        }
        if self.rng.chance(40) {
            self.gap();
            self.value();
        }
        self.clauses();
    }

    fn condition(&mut self) {
        self.cond_atom();
        for _ in 0..self.rng.below(3) {
            self.gap();
            let join = self.rng.pick(&["and", "or"]);
            self.push(join);
            self.gap();
            self.cond_atom();
        }
    }

    fn cond_atom(&mut self) {
        match self.rng.below(5) {
            0 => {
                self.push("reached");
                self.gap();
                if self.rng.chance(50) {
                    self.name();
                    self.gap();
                }
                self.push("within");
                self.gap();
                self.expr();
            }
            1 if self.depth < 3 => {
                self.depth += 1;
                self.push("(");
                self.space();
                self.condition();
                self.space();
                self.push(")");
                self.depth -= 1;
            }
            _ => {
                let metric = self.rng.pick(&["force", "speed", "time", "distance"]);
                self.push(metric);
                self.space();
                let op = self.rng.pick(&[">", ">=", "<", "<="]);
                self.push(op);
                self.space();
                self.expr();
            }
        }
    }

    fn phase(&mut self) {
        self.push("phase");
        self.gap();
        self.name();
        if self.rng.chance(50) {
            self.gap();
            self.push("for");
            self.gap();
            self.expr();
        }
        if self.rng.chance(60) {
            self.gap();
            self.push("until");
            self.gap();
            self.condition();
        }
        self.space();
        self.block(true);
    }

    fn stmt(&mut self, in_task: bool) {
        match self.rng.below(8) {
            0 if in_task && self.depth < 3 => {
                self.depth += 1;
                self.phase();
                self.depth -= 1;
            }
            1 if in_task => {
                self.push("use");
                self.gap();
                self.name();
                self.space();
                self.push("=");
                self.space();
                let f = self.rng.pick(FUNCTIONS);
                self.push(f);
                let n = self.rng.below(3);
                self.list("(", ")", n, Gen::expr);
            }
            _ => self.statement(),
        }
    }

    fn block(&mut self, in_task: bool) {
        self.push("{");
        let n = self.rng.below(5);
        if n == 0 {
            match self.rng.below(4) {
                0 => self.push(" ; "),
                1 => self.newline(),
                _ => self.space(),
            }
            self.push("}");
            return;
        }
        let multiline = self.rng.chance(70);
        if multiline {
            self.newline();
        } else {
            self.space();
        }
        for i in 0..n {
            if i > 0 {
                match self.rng.below(6) {
                    0 => self.push("; "),
                    1 => self.push(";"),
                    2 => {
                        self.newline();
                        self.newline();
                    }
                    3 if multiline => self.push(";\n"),
                    _ => self.newline(),
                }
            }
            if multiline {
                self.push("    ");
            }
            self.stmt(in_task);
        }
        match self.rng.below(4) {
            0 => self.push(";"),
            1 => self.push(" "),
            _ if multiline => self.newline(),
            _ => {}
        }
        self.push("}");
    }

    fn param(&mut self) {
        self.name();
        match self.rng.below(4) {
            0 => {
                self.space();
                self.push(":");
                self.space();
                self.unit();
            }
            1 => {
                self.push(": 1");
            }
            _ => {}
        }
    }

    fn item(&mut self) {
        match self.rng.below(8) {
            0 => {
                self.push("robot ");
                self.name();
                self.push(" = ");
                match self.rng.below(3) {
                    0 => {
                        self.push("planar ");
                        self.block(false);
                    }
                    1 => {
                        self.push("spherical");
                        self.space();
                        self.block(false);
                    }
                    _ => {
                        self.push("urdf ");
                        self.string();
                        self.clauses();
                        if self.rng.chance(50) {
                            self.space();
                            self.block(false);
                        }
                    }
                }
            }
            1 => {
                self.push("endpoint ");
                self.block(false);
            }
            2 => {
                self.push("world");
                self.space();
                self.block(false);
            }
            3 | 4 => {
                self.push("let ");
                self.name();
                self.space();
                self.push("=");
                self.space();
                self.expr();
            }
            5 => {
                self.push("def ");
                self.name();
                self.space();
                let n = self.rng.below(4);
                self.list("(", ")", n, Gen::param);
                self.space();
                self.push("=");
                self.space();
                if self.rng.chance(50) {
                    self.block(false);
                } else {
                    let head = self.rng.pick(NAMED_HEADS);
                    self.push(head);
                    if self.rng.chance(40) {
                        self.gap();
                        self.value();
                    }
                    self.clauses();
                }
            }
            _ => {
                self.push("task ");
                self.name();
                self.space();
                self.block(true);
            }
        }
    }

    fn file(&mut self) {
        if self.rng.chance(30) {
            self.push("// A generated file.\n");
        }
        if self.rng.chance(20) {
            self.newline();
        }
        let n = self.rng.below(6);
        for i in 0..n {
            if i > 0 {
                self.newline();
                if self.rng.chance(40) {
                    self.newline();
                }
            }
            self.item();
            if self.rng.chance(20) {
                self.push(" // trailing");
            }
        }
        if self.rng.chance(50) {
            self.newline();
        }
    }
}

fn generate(seed: u64) -> String {
    let mut g = Gen {
        rng: Rng(seed),
        out: String::new(),
        depth: 0,
    };
    g.file();
    g.out
}

/// Snippets inserted by mutations: the grammar's punctuation, words and traps.
const SNIPPETS: &[&str] = &[
    " ", "\n", "\r", "\t", ",", ";", "(", ")", "[", "]", "{", "}", "-", "+", "*", "/", "^", "//",
    "\"", "\\", "%", "=", ":", ">", "<=", "m", "kg", "1", ".", "e", "E5", "and", "or", "phase",
    "use", "on", "µ", "for", "until", "reached", "within", "link", "at", "x", "f(", ", )", "\n,",
    "é", "^-", "1e", "let", "task", "robot",
];

/// Applies one mutation chosen by `choice` at byte `at` (snapped to a char boundary).
fn mutate(source: &mut String, at: usize, choice: usize, len: usize) {
    if source.is_empty() {
        source.push_str(SNIPPETS[choice % SNIPPETS.len()]);
        return;
    }
    let mut at = at % (source.len() + 1);
    while !source.is_char_boundary(at) {
        at -= 1;
    }
    let mut end = (at + len % 8).min(source.len());
    while !source.is_char_boundary(end) {
        end -= 1;
    }
    match choice % 4 {
        0 => source.replace_range(at..end, ""),
        1 => source.insert_str(at, SNIPPETS[(choice / 4) % SNIPPETS.len()]),
        2 => {
            let slice = source[at..end].to_string();
            source.insert_str(at, &slice);
        }
        _ => source.replace_range(at..end, SNIPPETS[(choice / 4) % SNIPPETS.len()]),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(1500)))]

    #[test]
    fn generated_programs_agree(seed in any::<u64>()) {
        let source = generate(seed);
        prop_assert_eq!(check(&source), Outcome::BothAccept, "generated program: {}", source);
    }

    #[test]
    fn mutated_programs_agree(
        seed in any::<u64>(),
        mutations in proptest::collection::vec((any::<usize>(), any::<usize>(), any::<usize>()), 1..5),
    ) {
        let mut source = generate(seed);
        for (at, choice, len) in mutations {
            mutate(&mut source, at, choice, len);
        }
        check(&source);
    }
}

/// The number of proptest cases: `PROPTEST_CASES` if set, else `default`.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

// ---------------------------------------------------------------- corpora

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the grammar crate is in the workspace")
        .to_path_buf()
}

fn imp_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if path.is_dir() {
            if name != "target" && name != ".git" {
                imp_files(&path, out);
            }
        } else if path.extension().is_some_and(|e| e == "imp") {
            out.push(path);
        }
    }
}

#[test]
fn every_imp_file_in_the_repository_agrees() {
    let mut files = Vec::new();
    imp_files(&repo_root(), &mut files);
    assert!(files.len() > 50, "found only {} .imp files", files.len());
    let mut accepted = 0;
    for path in &files {
        let source = std::fs::read_to_string(path).expect("readable .imp file");
        if check(&source) == Outcome::BothAccept {
            accepted += 1;
        }
    }
    assert!(
        accepted > 30,
        "only {accepted} of {} files parse",
        files.len()
    );
}

#[test]
fn the_fuzz_corpus_agrees() {
    let dir = repo_root().join("fuzz/corpus/check");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return;
    };
    for entry in entries.flatten() {
        let Ok(bytes) = std::fs::read(entry.path()) else {
            continue;
        };
        if let Ok(source) = std::str::from_utf8(&bytes) {
            check(source);
        }
    }
}

#[test]
fn mutations_of_the_examples_agree() {
    let mut files = Vec::new();
    imp_files(&repo_root().join("examples"), &mut files);
    imp_files(&repo_root().join("tests/ui/ok"), &mut files);
    let mut rng = Rng(7);
    for path in &files {
        let original = std::fs::read_to_string(path).expect("readable .imp file");
        for _ in 0..40 {
            let mut source = original.clone();
            for _ in 0..1 + rng.below(3) {
                let (at, choice, len) =
                    (rng.below(usize::MAX), rng.below(usize::MAX), rng.below(8));
                mutate(&mut source, at, choice, len);
            }
            check(&source);
        }
    }
}

#[test]
fn deep_nesting_hands_over_to_pest() {
    let deep = format!("let x = {}1{}", "(".repeat(300), ")".repeat(300));
    assert_eq!(fast::parse(&deep), Err(Fallback::TooDeep));
    let shallow = format!("let x = {}1{}", "(".repeat(20), ")".repeat(20));
    assert_eq!(check(&shallow), Outcome::BothAccept);
}

#[test]
fn tricky_cases_agree() {
    for source in [
        "",
        "\n\n",
        "let x = 1",
        "let x = 10 m/ s",
        "let x = 10 m//s\n",
        "let x = 2 %^2",
        "let x = 5 Nm",
        "let x = (1, 2\n,)",
        "let x = (1, 2,\n)",
        "let x = (1,)",
        "let x = f ()",
        "let x = 1e",
        "let x = 1 m/s^-2147483648",
        "let x = 1 µm",
        "task t { foo 1e x }",
        "task t { link length 0.5 m }",
        "task t { ; }",
        "task t {;a}",
        "task t { a ;; b ; }",
        "task t { phase p until ( force > 1 N ) { } }",
        "task t { phase p until force > 1 N and { } }",
        "task t { x (force 1 N, position 2 mm) }",
        "task t { x (1, 2) mm }",
        "task t { x \"a\\q\" }",
        "def f(x: 10) = hill",
        "def f(x: m, y: 1,) = { valley v at x }",
        "robot r = urdf \"a.urdf\" tip link7, base link0 { joint j }",
        "let x = 1 // c\r\nlet y = 2\r",
    ] {
        check(source);
    }
}

/// Prints the pest error for one generated program:
/// `SEED=… cargo test -p imp-grammar --test differential debug_seed -- --ignored --nocapture`.
#[test]
#[ignore]
fn debug_seed() {
    let seed: u64 = std::env::var("SEED").unwrap().parse().unwrap();
    let source = generate(seed);
    if let Err(e) = imp_grammar::parse_reference(&source) {
        let at = e.span().start;
        let from = source.floor_char_boundary(at.saturating_sub(120));
        let to = source.floor_char_boundary((at + 20).min(source.len()));
        println!("{e:?}\n{:?}", &source[from..to]);
    }
}
