//! The benchmarks measure what they say: the states `runtime/benches/sim.rs` and
//! `count.rs` start from differ in q from one call to the next, and one step of every
//! step template moves the arm, so no benchmarked call is served by the q-keyed cache.

#[path = "run_helpers.rs"]
mod helpers;
#[path = "../benches/common/states.rs"]
mod states;

#[test]
fn tick_states_never_repeat_q() {
    for program in [helpers::planar_ten_program(), helpers::panda_program()] {
        let tick_states = states::tick_states(&program.world.start_q);
        assert_eq!(tick_states.len(), states::TICK_STATES);
        states::assert_states_differ(&tick_states);
    }
}

#[test]
fn every_benchmarked_step_changes_q() {
    for program in [
        helpers::planar_ten_program(),
        helpers::panda_program(),
        helpers::panda_pose_program(),
    ] {
        let templates = states::step_templates(&program);
        assert_eq!(templates.len(), states::STEP_TEMPLATES);
        states::assert_steps_move(&templates);
        // The templates are distinct states, not one state sixteen times.
        for pair in templates.windows(2) {
            assert_ne!(pair[0].plant().q, pair[1].plant().q);
        }
    }
}
