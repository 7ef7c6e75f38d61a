//! Fuzz target: arbitrary bytes through the whole compile pipeline — parse,
//! check, lowering, the runtime's validator and every analysis (what
//! `imp check` and `imp compile` run).
//!
//! Valid UTF-8 input goes to `imp_compiler::compile`. It must not panic; a
//! result with an error holds no program; every program it returns must pass
//! the runtime's `Program::validate` (the compiler never writes a program the
//! loader would refuse) and must write to RON and load back equal.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(source) = std::str::from_utf8(data) else {
        return;
    };
    let compiled = imp_compiler::compile(source, "fuzz.imp", &imp_compiler::NoFiles);
    if compiled.has_errors() {
        assert!(
            compiled.programs.is_empty(),
            "a compile with errors returned programs"
        );
        return;
    }
    for program in &compiled.programs {
        if let Err(error) = program.validate() {
            panic!("a compiled program fails the runtime's validator: {error}");
        }
        let written = program.to_ron();
        let back = match imp_runtime::program::Program::from_ron(&written) {
            Ok(back) => back,
            Err(error) => panic!("a compiled program does not load back: {error}\n---\n{written}"),
        };
        assert_eq!(&back, program, "a compiled program changed through RON");
    }
});
