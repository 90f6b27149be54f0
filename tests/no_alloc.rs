//! fmi2DoStep and the per-step fmi2SetReal/fmi2GetReal of both models do not touch the heap
//! (no heap allocation inside fmi2DoStep). A counting global allocator watches the
//! FMI layer's `Instance` (the code behind the C entry points) during a closed loop of both
//! models, after a warm-up.

use fmi::{Instance, Model, Status};
use knuckle::controller::AdaptiveFeedforward;
use knuckle::plant::KnuckleCylinder;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Count only on the test's own thread (the test harness allocates on others).
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn counting() -> bool {
    COUNTING.try_with(|c| c.get()).unwrap_or(false)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if counting() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        System.realloc(p, l, n)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn vr<M: Model>(name: &str) -> u32 {
    M::variables()
        .iter()
        .position(|v| v.name == name)
        .expect(name) as u32
}

fn ready<M: Model>() -> Instance<M> {
    let guid: &'static str = Box::leak(fmi::guid::<M>().unwrap().into_boxed_str());
    let sink = |_: &str, _: Status, _: &str, _: &str| {};
    let mut i = Instance::<M>::new("noalloc", guid, false, Box::new(sink));
    assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    i
}

#[test]
fn closed_loop_steps_do_not_allocate() {
    let mut c = ready::<AdaptiveFeedforward>();
    let mut p = ready::<KnuckleCylinder>();
    let (c_x, c_u) = (
        vr::<AdaptiveFeedforward>("x"),
        vr::<AdaptiveFeedforward>("u"),
    );
    let c_out: Vec<u32> = ["u", "e", "z_ff_pos", "z_ff_neg"]
        .iter()
        .map(|n| vr::<AdaptiveFeedforward>(n))
        .collect();
    let p_out: Vec<u32> = ["x", "v", "p_A", "p_B"]
        .iter()
        .map(|n| vr::<KnuckleCylinder>(n))
        .collect();
    let p_u = vr::<KnuckleCylinder>("u");
    let (mut cv, mut pv) = ([0.0; 4], [0.0; 4]);
    let h = 1e-3;
    let mut step = |k: usize| {
        let t = k as f64 * h;
        let mut x = [0.0];
        assert_eq!(p.get_real(&[p_out[0]], &mut x), Status::Ok);
        assert_eq!(c.set_real(&[c_x], &x), Status::Ok);
        assert_eq!(c.do_step(t, h), Status::Ok);
        let mut u = [0.0];
        assert_eq!(c.get_real(&[c_u], &mut u), Status::Ok);
        assert_eq!(p.set_real(&[p_u], &u), Status::Ok);
        assert_eq!(p.do_step(t, h), Status::Ok);
        assert_eq!(c.get_real(&c_out, &mut cv), Status::Ok);
        assert_eq!(p.get_real(&p_out, &mut pv), Status::Ok);
    };
    for k in 0..1000 {
        step(k);
    }
    COUNTING.with(|c| c.set(true));
    // 20 s: hold, ramps and the first retraction, so every branch of both models runs.
    for k in 1000..20_000 {
        step(k);
    }
    COUNTING.with(|c| c.set(false));
    let n = ALLOCS.load(Ordering::SeqCst);
    assert_eq!(n, 0, "{n} heap allocations in 19,000 closed-loop steps");
    assert!(
        pv[0] < 0.52 - 0.1,
        "the loop moved the cylinder: x = {}",
        pv[0]
    );
}
