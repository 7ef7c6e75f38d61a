//! Fuzz target: the program loader. Arbitrary text given to `imp run FILE.ron`
//! must load or be rejected with a coded error — never panic — and a program
//! that loads must write and load back to itself.

#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(program) = imp_runtime::program::Program::from_ron(text) {
        let written = program.to_ron();
        let back = imp_runtime::program::Program::from_ron(&written)
            .expect("a program the loader accepted loads back from its own RON");
        assert_eq!(back.to_ron(), written);
        // The runtime builds what it accepted, or refuses it with a code.
        let _ = imp_runtime::sim::Simulation::new(
            &back,
            &imp_runtime::sim::RunOptions {
                duration: Some(0.01),
                ..Default::default()
            },
        );
    }
});
