//! Which large allocations are live at a job's peak of heap memory (issue 20's bytes per
//! triangle): `peak_blocks <mesh> curvature|export [OUT_DIR]` runs the CLI's sequence for the
//! job under a counting allocator (the `hodge` binary's [`HugePageAlloc`] underneath) and prints
//! the blocks of at least 1 MiB that were live when the heap was largest, each with the frames
//! of this crate that allocated it, then every large block the job asked for by allocating
//! line (a reallocation counts its growth only). The lines need line tables: build it with
//! `--profile profiling`. A profiling aid, not a benchmark: capturing backtraces makes the run
//! slow.

use hodge::Surface;
use hodge::export::{ExportFormat, ExportOptions, Quantity};
use hodge::geometry::DegeneratePolicy;
use hodge::memory::HugePageAlloc;
use hodge::operators::MassKind;
use std::alloc::{GlobalAlloc, Layout};
use std::cell::Cell;
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

const TRACKED: usize = 1 << 20;

struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
/// Blocks of at least [`TRACKED`] bytes: address → (size, where).
static BLOCKS: Mutex<Option<HashMap<usize, (usize, Where)>>> = Mutex::new(None);

type Where = std::sync::Arc<std::backtrace::Backtrace>;
/// The blocks at the largest peak seen so far, with that peak.
static AT_PEAK: Mutex<Option<Snapshot>> = Mutex::new(None);

/// Every block of at least [`TRACKED`] bytes allocated (live or freed), in order, with the
/// bytes it added (a reallocation: its growth).
static ALL: Mutex<Vec<(usize, Where)>> = Mutex::new(Vec::new());

/// A peak of the heap and the large blocks live at it.
type Snapshot = (usize, Vec<(usize, Where)>);

thread_local! {
    static INSIDE: Cell<bool> = const { Cell::new(false) };
}

/// The source lines of this crate's frames in a backtrace, innermost first, one line.
fn ours(bt: &std::backtrace::Backtrace) -> String {
    let text = format!("{bt}");
    let mut frames: Vec<String> = Vec::new();
    for line in text.lines() {
        if let Some(at) = line.trim().strip_prefix("at ./src/") {
            let at = at.rsplit_once(':').map_or(at, |(l, _)| l).to_string();
            if frames.last() != Some(&at) {
                frames.push(at);
            }
        }
    }
    frames.truncate(5);
    frames.join(" < ")
}

/// Whether this thread is inside the bookkeeping (whose own allocations are not counted).
fn inside() -> bool {
    INSIDE.with(|i| i.get())
}

/// Count a block of `size` bytes at `p`; `asked` of them are new to the job (a
/// reallocation's growth: a shrink, or the part a block already had, needs no fresh memory).
fn record(p: *mut u8, size: usize, asked: usize) {
    if inside() {
        return;
    }
    INSIDE.with(|i| i.set(true));
    let live = LIVE.fetch_add(size, Relaxed) + size;
    if size >= TRACKED {
        let bt = std::sync::Arc::new(std::backtrace::Backtrace::force_capture());
        BLOCKS
            .lock()
            .unwrap()
            .get_or_insert_with(HashMap::new)
            .insert(p as usize, (size, bt.clone()));
        if asked > 0 {
            ALL.lock().unwrap().push((asked, bt));
        }
    }
    if live > PEAK.load(Relaxed) + TRACKED / 2 || (live > PEAK.load(Relaxed) && size >= TRACKED) {
        PEAK.fetch_max(live, Relaxed);
        let snapshot: Vec<(usize, Where)> = BLOCKS
            .lock()
            .unwrap()
            .as_ref()
            .map(|b| b.values().cloned().collect())
            .unwrap_or_default();
        *AT_PEAK.lock().unwrap() = Some((live, snapshot));
    }
    INSIDE.with(|i| i.set(false));
}

fn forget(p: *mut u8, size: usize) {
    if inside() {
        return;
    }
    INSIDE.with(|i| i.set(true));
    LIVE.fetch_sub(size, Relaxed);
    if size >= TRACKED
        && let Some(b) = BLOCKS.lock().unwrap().as_mut()
    {
        b.remove(&(p as usize));
    }
    INSIDE.with(|i| i.set(false));
}

// SAFETY: forwards to HugePageAlloc with the caller's layout; the bookkeeping never touches
// the blocks.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        let p = unsafe { HugePageAlloc.alloc(layout) };
        record(p, layout.size(), layout.size());
        p
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        let p = unsafe { HugePageAlloc.alloc_zeroed(layout) };
        record(p, layout.size(), layout.size());
        p
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        forget(p, layout.size());
        // SAFETY: the caller's contract, forwarded.
        unsafe { HugePageAlloc.dealloc(p, layout) }
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        forget(p, layout.size());
        // SAFETY: the caller's contract, forwarded.
        let q = unsafe { HugePageAlloc.realloc(p, layout, new) };
        record(q, new, new.saturating_sub(layout.size()));
        q
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let usage = "usage: peak_blocks <mesh> curvature|export [OUT_DIR]";
    let mesh = a.get(1).expect(usage);
    let job = a.get(2).expect(usage);
    let surface = Surface::load(mesh, DegeneratePolicy::Error).expect("mesh");
    match job.as_str() {
        "curvature" => {
            std::hint::black_box(surface.curvature(MassKind::Mixed).expect("curvature"));
            std::hint::black_box(surface.curvature_summary(MassKind::Mixed).expect("summary"));
        }
        "export" => {
            let dir = a.get(3).expect(usage);
            let requests = Quantity::parse_requests("L,M").expect("requests");
            let opts = ExportOptions {
                format: ExportFormat::Npz,
                force: true,
                ..Default::default()
            };
            hodge::export::export_requests(&surface, &requests, dir.as_ref(), &opts)
                .expect("export");
        }
        j => panic!("unknown job {j}: {usage}"),
    }
    INSIDE.with(|i| i.set(true));
    let (peak, blocks) = AT_PEAK.lock().unwrap().take().expect("a peak");
    let mut blocks: Vec<(usize, String)> = blocks.into_iter().map(|(s, w)| (s, ours(&w))).collect();
    blocks.sort_by_key(|b| std::cmp::Reverse(b.0));
    let big: usize = blocks.iter().map(|b| b.0).sum();
    println!(
        "peak heap {:.1} MB: {:.1} MB in {} blocks of at least 1 MiB, {:.1} MB in smaller ones",
        peak as f64 / 1e6,
        big as f64 / 1e6,
        blocks.len(),
        (peak - big) as f64 / 1e6
    );
    for (size, w) in blocks {
        println!("{:>8.1} MB  {w}", size as f64 / 1e6);
    }
    // All large blocks by allocating lines: what the job asks of the allocator in all (fresh
    // memory, mostly, for a process).
    let all = std::mem::take(&mut *ALL.lock().unwrap());
    let mut by_site: HashMap<String, (usize, usize)> = HashMap::new();
    for (size, w) in &all {
        let e = by_site.entry(ours(w)).or_default();
        e.0 += size;
        e.1 += 1;
    }
    let total: usize = all.iter().map(|b| b.0).sum();
    let mut sites: Vec<_> = by_site.into_iter().collect();
    sites.sort_by_key(|s| std::cmp::Reverse(s.1.0));
    println!(
        "all blocks of at least 1 MiB: {:.1} MB in {}",
        total as f64 / 1e6,
        all.len()
    );
    for (w, (bytes, n)) in sites {
        println!("{:>8.1} MB  {n:>3}×  {w}", bytes as f64 / 1e6);
    }
}
