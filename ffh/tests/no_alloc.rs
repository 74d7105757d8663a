//! Evaluation, selection and the penalty clock allocate nothing: counted by a
//! global allocator wrapper. The `unsafe` is the `GlobalAlloc` contract
//! itself, forwarded unchanged to the system allocator; this test binary is
//! the only place it exists.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use ffh::{cosine_lobe, GraphBuilder, Rule, Width};

struct Counting;

thread_local! {
    /// Allocations made by this thread (the test harness's own threads
    /// allocate too, and must not count).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // `try_with`: a thread being torn down has no counter left; skip it.
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: same layout contract as the caller's, forwarded.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn evaluating_a_built_graph_allocates_nothing() {
    let at_start = allocations();
    let mut b = GraphBuilder::new();
    let motivation = b.constant("motivation", 4.0);
    let night = b.stimulus("night", Width::Scalar);
    let goal = b.stimulus("goal", Width::Directional);
    let avoid = b.stimulus("avoid", Width::Directional);
    let drive = b.node("drive", Rule::Multiplicative, Width::Scalar);
    let pull = b.node("pull", Rule::Multiplicative, Width::Directional);
    let approach = b.action("approach", Rule::Tyrrell { alpha: 0.5, beta: 0.5 }, Width::Directional);
    let rest = b.action("rest", Rule::Additive, Width::Scalar);
    let patience = b.temporal_penalty("patience", 0.99, 0.1, approach);
    b.edge(motivation, drive, 1.0).edge(night, drive, 1.0).edge(patience, drive, 1.0);
    b.edge(drive, pull, 1.0).edge(goal, pull, 1.0);
    b.edge(pull, approach, 1.0).edge_spread(avoid, approach, 1.0, 0.5);
    b.edge(motivation, rest, 0.05);
    let mut g = b.build().expect("valid graph");
    assert!(allocations() > at_start, "the counter sees the builder's allocations");
    g.set(night, 0.8);
    g.set_bins(avoid, cosine_lobe(0.0, -1.0));
    g.evaluate();

    let before = allocations();
    let mut picked = 0usize;
    for k in 0..10_000 {
        g.set_bins(goal, cosine_lobe(k as f32 * 0.01, 0.5));
        let s = g.evaluate();
        picked += usize::from(s.action == approach);
        g.advance(0.1, k % 7 == 0);
    }
    let after = allocations();
    assert_eq!(after - before, 0, "allocations during 10 000 evaluations");
    assert!(picked > 0);
}
