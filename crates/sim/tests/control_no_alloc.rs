//! A metrics-only closed-loop run allocates nothing per step (counted by a global allocator).

use std::alloc::{GlobalAlloc, Layout, System};

use sim::control_spec::ControlScenarioSpec;

struct Counting;

thread_local! {
    // Per thread: the test harness allocates on its own threads while a test runs.
    static ALLOCATIONS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
        let before = ALLOCATIONS.with(|c| c.get());
        let m = s.evaluate(halvings).unwrap();
        assert!(m.iae > 0.0);
        ALLOCATIONS.with(|c| c.get()) - before
    };
    // 10 000 and 20 000 steps: the same (small) number of allocations, not one per step.
    let (a, b) = (count(0), count(1));
    assert_eq!(a, b);
    assert!(a < 10, "{a} allocations");
}
