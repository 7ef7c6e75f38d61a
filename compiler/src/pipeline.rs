//! The compiler's one straight pipeline: parse once, check (which resolves
//! the file into the checked tree), lower the tree to a `Program` per task,
//! validate it with the runtime's validator, then analyse each finished
//! program.

use imp_runtime::program::Program;

use crate::diag::Diag;
use crate::lower::Files;

/// The result of compiling a file: a program per task (when there are no
/// errors) and every diagnostic.
pub struct Compiled {
    pub programs: Vec<Program>,
    pub diags: Vec<Diag>,
}

impl Compiled {
    pub fn has_errors(&self) -> bool {
        self.diags.iter().any(Diag::is_error)
    }
}

/// Compiles source text: parses it once, checks it, lowers every task and
/// proves what can be proved. `file` names the source for locations and for
/// resolving the paths it names.
pub fn compile(source: &str, file: &str, files: &dyn Files) -> Compiled {
    let ast = match imp_grammar::parse(source) {
        Ok(ast) => ast,
        Err(e) => {
            return Compiled {
                programs: Vec::new(),
                diags: vec![Diag::Syntax(e)],
            };
        }
    };
    // One line index for the file: the checker's helps and lowering's
    // locations read it.
    let source = crate::report::SourceFile::new(file, source);
    let (tree, mut diags) = crate::check::check_tree(&ast, &source);
    if diags.iter().any(Diag::is_error) {
        return Compiled {
            programs: Vec::new(),
            diags,
        };
    }
    let (tasks, lowering) = crate::lower::lower(&tree, &source, files);
    diags.extend(lowering);
    let mut programs = Vec::new();
    for (mut task, info) in tasks {
        // The runtime's validator first: the analyses assume finite,
        // positive values (an infinite stiffness has no eigenvalues).
        let invalid = crate::validate::validate(&task);
        let stop = !invalid.is_empty();
        diags.extend(invalid);
        if stop {
            continue;
        }
        let (found, certificates) = crate::analysis::analyse(&task, &info);
        let refuted = found.iter().any(Diag::is_error);
        diags.extend(found);
        task.program.certificates = certificates;
        // Never write a program the loader would refuse: what the analyses
        // did not report is the checker's bug, reported as one.
        if !refuted && let Some(v) = task.program.violations().first() {
            diags.push(crate::validate::diagnostic(&task, v));
            continue;
        }
        programs.push(task.program);
    }
    let mut seen = std::collections::HashSet::new();
    diags.retain(|d| seen.insert((d.to_string(), d.span())));
    diags.sort_by_key(|d| (d.span().start, d.span().end));
    let programs = if diags.iter().any(Diag::is_error) {
        Vec::new()
    } else {
        programs
    };
    Compiled { programs, diags }
}

#[cfg(test)]
mod tests {
    /// A file of two tasks, a definition used twice and a world: `compile`
    /// parses it once (issue 10: the checker and lowering read one tree), and
    /// so does `check`.
    #[test]
    fn a_compile_parses_its_file_once() {
        let source = format!(
            "{}
def keepout(center: m) = hill at center radius 30 mm height 0.1 J
task a {{
    valley v at (0.5 m, 0.3 m) stiffness 100 N/m damping 20 N*s/m
    use post = keepout((0.3 m, 0.3 m))
}}
task b {{
    valley w at (0.4 m, 0.3 m) stiffness 100 N/m damping 20 N*s/m
    use post = keepout((0.6 m, 0.2 m))
}}
world {{
    start q (30 deg, 60 deg)
}}
",
            crate::preamble::PLANAR_ARM
        );
        let before = imp_grammar::parses_on_this_thread();
        let compiled = super::compile(&source, "t.imp", &crate::NoFiles);
        assert!(!compiled.has_errors(), "{:?}", compiled.diags);
        assert_eq!(compiled.programs.len(), 2);
        assert_eq!(imp_grammar::parses_on_this_thread() - before, 1);
        let before = imp_grammar::parses_on_this_thread();
        let _ = crate::check(&source);
        assert_eq!(imp_grammar::parses_on_this_thread() - before, 1);
    }
}
