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
    let (tree, mut diags) = crate::check::check_tree(&ast, source);
    if diags.iter().any(Diag::is_error) {
        return Compiled {
            programs: Vec::new(),
            diags,
        };
    }
    let (tasks, lowering) = crate::lower::lower(&tree, source, file, files);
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
