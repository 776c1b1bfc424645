//! Live heap bytes and allocations of a loaded machine (a counting allocator around the system's): for
//! finding what the model's memory is made of. `cargo run --release -p rafcon-format --example heap_count -- DIR`

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

struct Counting;
static BYTES: AtomicIsize = AtomicIsize::new(0);
static BLOCKS: AtomicIsize = AtomicIsize::new(0);

// SAFETY: forwards to the system allocator and only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        BYTES.fetch_add(l.size() as isize, Ordering::Relaxed);
        BLOCKS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same layout as asked.
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        BYTES.fetch_sub(l.size() as isize, Ordering::Relaxed);
        BLOCKS.fetch_sub(1, Ordering::Relaxed);
        // SAFETY: p was allocated with l.
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn main() {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: heap_count DIR");
        std::process::exit(2);
    };
    sizes();
    let (b0, n0) = (BYTES.load(Ordering::Relaxed), BLOCKS.load(Ordering::Relaxed));
    let loaded = rafcon_format::load(std::path::Path::new(&dir));
    let (b1, n1) = (BYTES.load(Ordering::Relaxed), BLOCKS.load(Ordering::Relaxed));
    let states = loaded.machine.as_ref().map_or(0, |m| {
        let mut n = 0;
        m.walk(false, &mut |_, _| n += 1);
        n
    });
    println!(
        "loaded: {} states, {:.1} MiB in {} blocks ({:.0} bytes, {:.1} blocks per state)",
        states,
        (b1 - b0) as f64 / 1048576.0,
        n1 - n0,
        (b1 - b0) as f64 / states.max(1) as f64,
        (n1 - n0) as f64 / states.max(1) as f64
    );
    if let Some(m) = &loaded.machine {
        let mut parts: Vec<(&str, isize)> = Vec::new();
        let mut keep: Vec<Box<dyn std::any::Any>> = Vec::new();
        let mut measure = |name: &'static str, f: &mut dyn FnMut(&rafcon_model::State) -> Box<dyn std::any::Any>| {
            let b = BYTES.load(Ordering::Relaxed);
            m.walk(false, &mut |_, s| keep.push(f(s)));
            parts.push((name, BYTES.load(Ordering::Relaxed) - b));
        };
        measure("meta", &mut |s| Box::new(s.meta.clone()));
        measure("semantic_data", &mut |s| Box::new(s.semantic_data.clone()));
        measure("ports+outcomes", &mut |s| {
            Box::new((s.outcomes.clone(), s.input_data_ports.clone(), s.output_data_ports.clone()))
        });
        measure("transitions", &mut |s| Box::new(s.container().map(|c| c.transitions.clone())));
        measure("data_flows", &mut |s| Box::new(s.container().map(|c| c.data_flows.clone())));
        for (n, b) in parts {
            println!("  {n}: {:.1} MiB (as clones, with {} boxes of {} bytes)", b as f64 / 1048576.0, states, 16);
        }
    }
    let folders = std::mem::take(&mut { loaded.folders });
    let b2 = BYTES.load(Ordering::Relaxed);
    drop(folders);
    println!("of which the folder table: {:.1} MiB", (b2 - BYTES.load(Ordering::Relaxed)) as f64 / 1048576.0);
}
fn sizes() {
    use rafcon_model::*;
    println!(
        "State {} DataPort {} Value {} Outcome {} Transition {} DataFlow {} DataType {} StateKind {}",
        size_of::<State>(),
        size_of::<DataPort>(),
        size_of::<Value>(),
        size_of::<Outcome>(),
        size_of::<Transition>(),
        size_of::<DataFlow>(),
        size_of::<DataType>(),
        size_of::<StateKind>()
    );
}
