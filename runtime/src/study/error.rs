//! Why a study cannot be set up or merged (codes E1301–E1329). Codes are never
//! renumbered or reused.

use miette::Diagnostic;
use thiserror::Error;

use crate::sim::RuntimeError;

/// Everything that stops a study before it runs, or a merge of partial studies.
/// A run that fails inside a study (it diverged, say) is not an error: the study
/// records it as a failed run.
#[derive(Clone, Debug, PartialEq, Error, Diagnostic)]
pub enum StudyError {
    /// A parameter name the study does not know.
    #[error("unknown study parameter `{name}`")]
    #[diagnostic(
        code(E1301),
        help(
            "vary one of: `model error mass`, `model error length`, `model error friction`, `start q`, `noise seed`, `invader NAME time`"
        )
    )]
    UnknownParameter { name: String },

    /// A range that is not `LOW..HIGH`.
    #[error("`{text}` is not a range for `{parameter}`")]
    #[diagnostic(
        code(E1302),
        help(
            "write a range as `LOW..HIGH`, e.g. `-30%..30%` for a ratio or `-2deg..2deg` for `start q`"
        )
    )]
    MalformedRange { parameter: String, text: String },

    /// A range whose values are out of bounds for its parameter.
    #[error("the range of `{parameter}` is out of bounds: {reason}")]
    #[diagnostic(
        code(E1303),
        help(
            "give finite bounds with LOW ≤ HIGH; ratios must stay above -100 % (a mass, length or time of zero is no arm)"
        )
    )]
    RangeOutOfBounds { parameter: String, reason: String },

    /// A number of runs out of range.
    #[error("a study needs between 1 and {max} runs, got {runs}")]
    #[diagnostic(
        code(E1304),
        help("choose `--runs` from 1 to 1000000; split a larger study into several seeds")
    )]
    Runs { runs: u64, max: u64 },

    /// A shard that is not `K/N` with 1 ≤ K ≤ N.
    #[error("`{text}` is not a shard")]
    #[diagnostic(
        code(E1305),
        help("write `--shard K/N` with 1 ≤ K ≤ N, e.g. `--shard 2/4` for the second of four")
    )]
    Shard { text: String },

    /// Partial results of different studies.
    #[error("the partial results are of different studies: {what} differs")]
    #[diagnostic(
        code(E1306),
        help(
            "merge only the shards of one study: the same task file, `--vary`, `--runs`, `--seed`, `--duration` and `--dt`"
        )
    )]
    DifferentStudies { what: String },

    /// Shards missing from a merge, or given twice.
    #[error("the shards do not make a whole study: {what}")]
    #[diagnostic(code(E1307), help("merge every shard `K/N` for K = 1…N exactly once"))]
    Shards { what: String },

    /// A partial result that cannot be read.
    #[error("`{name}` is not a partial study: {message}")]
    #[diagnostic(
        code(E1308),
        help(
            "give the files `imp study --partial OUT.json` (or `Study.to_json()` in Python) wrote, unchanged"
        )
    )]
    Partial { name: String, message: String },

    /// A parameter the program has nothing to vary for.
    #[error("`{parameter}` cannot be varied in task `{task}`: {reason}")]
    #[diagnostic(
        code(E1309),
        help(
            "vary what the task's world has: name an invader it declares, or give it `noise` before varying the noise seed"
        )
    )]
    NotApplicable {
        parameter: String,
        task: String,
        reason: String,
    },

    /// The same parameter varied twice.
    #[error("`{parameter}` is varied twice")]
    #[diagnostic(code(E1310), help("give each parameter one range"))]
    Repeated { parameter: String },

    /// The unperturbed program cannot run at all.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Run(#[from] RuntimeError),
}
