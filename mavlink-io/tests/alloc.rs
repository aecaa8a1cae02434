//! Encode + decode of a HIL_SENSOR allocates nothing once the caller's buffer exists.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use common::*;
use mavlink_io::{RxStats, Sequencer, encode};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Counts only on the thread under test: the test harness's own threads allocate as
    /// they please meanwhile.
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn hil_sensor_encode_decode_does_not_allocate() {
    let mut seq = Sequencer::new(1, 1);
    let mut buf = Vec::with_capacity(512);
    let mut stats = RxStats::default();
    let msg = hil_sensor(4000, 0);
    let mut decoded = 0u64;
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    COUNTING.with(|c| c.set(true));
    for _ in 0..1000 {
        buf.clear();
        encode(seq.next_header(), &msg, &mut buf);
        mavlink_io::decode_datagram(&buf, &mut stats, &mut |_, m| {
            decoded += u64::from(m == msg);
        });
    }
    COUNTING.with(|c| c.set(false));
    let after = ALLOCATIONS.load(Ordering::Relaxed);
    assert_eq!(decoded, 1000);
    assert_eq!(after - before, 0, "allocations in the encode/decode loop");
}
