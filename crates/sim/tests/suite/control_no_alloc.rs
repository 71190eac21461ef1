//! A metrics-only closed-loop run allocates nothing per step (counted by a global allocator).

use sim::control_spec::ControlScenarioSpec;

use crate::alloc_count::allocations;

#[test]
fn evaluating_the_paper_loop_allocates_a_constant_amount() {
    let path = format!(
        "{}/../../configs/iadrc/paper_pmdc.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let spec: ControlScenarioSpec =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let s = spec.validate().unwrap();
    let count = |halvings| {
        allocations(|| {
            let m = s.evaluate(halvings).unwrap();
            assert!(m.iae > 0.0);
        })
    };
    // 10 000 and 20 000 steps: the same (small) number of allocations, not one per step.
    let (a, b) = (count(0), count(1));
    assert_eq!(a, b);
    assert!(a < 10, "{a} allocations");
}
