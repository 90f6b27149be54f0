//! The step path of both FMUs, in both editions, makes no system call and allocates nothing
//! (issue 27): each case runs in a child process (this test executable, started again with
//! `KNUCKLE_RT_CHILD=<case>`) that loads the packaged FMUs (`target/fmu`, written by
//! `scripts/build_fmus.sh`), instantiates and initializes them with logging on in every
//! category, warms up, then installs a seccomp filter (SECCOMP_MODE_FILTER, a hand-written BPF
//! program) that allows `write`, `exit` and `exit_group` and kills the process on any other
//! system call, and runs at least 10^5 steps of the importer's stepping loop:
//!
//! * `cs2`, `cs3`: the closed loop in co-simulation (FMI 2.0 / 3.0), controller first: Set x,
//!   DoStep, Get of the controller's outputs, Set u, DoStep, Get of the plant's outputs; two
//!   controllers, `T_s` = 0 and `T_s` = 5 ms, so that both the sample and the hold path run;
//! * `me2`, `me3`: the plant in Model Exchange (explicit Euler at 0.1 ms: SetTime,
//!   SetContinuousStates, Set u, GetDerivatives, Get outputs, CompletedIntegratorStep, one
//!   Jacobian column by GetDirectionalDerivative per step) with the controller in co-simulation
//!   every millisecond;
//! * `bound`: the controller's largest step (10^6 samples, 1000 s at `T_s` = 1 ms) and a 10 s
//!   plant step (3·10^4 substeps) under the filter.
//!
//! Allocation is made a system call: the child runs with
//! `GLIBC_TUNABLES=glibc.malloc.mmap_threshold=0`, so that glibc's malloc serves every request
//! with `mmap` and every free with `munmap` (no free lists to reuse), and any heap allocation
//! after the filter kills the child. Two canaries check the method itself: a child that calls
//! `getpid` and one that allocates a `Vec` under the filter must both be killed (SIGSYS).
//! Logging: the FMUs' loggers are the test's callbacks, which count and `write(2)` the message;
//! the messages of initialization show they are live, and the loop reaches nothing else.
//!
//! A lock is not a system call unless contended (the child has one thread), so "no lock" rests
//! on the code: the layer's step path holds no Mutex (see docs/src/real-time.md).
//!
//! Where seccomp is not available (not Linux x86-64, or prctl refuses) the cases are skipped
//! with a message. `cargo test --release --test realtime [-- CASE]` runs all cases or those
//! whose name contains CASE.

#[path = "../common/mod.rs"]
mod common;

use std::ffi::{c_char, c_int, c_void, CStr};
use std::sync::atomic::{AtomicUsize, Ordering};

const CHILD: &str = "KNUCKLE_RT_CHILD";
/// Exit status of a child that found seccomp unavailable.
const SKIP: i32 = 77;
/// Steps under the filter in each loop case.
const STEPS: usize = 100_000;
const CASES: [(&str, bool); 7] = [
    // (case, killed on purpose)
    ("canary-syscall", true),
    ("canary-alloc", true),
    ("cs2", false),
    ("cs3", false),
    ("me2", false),
    ("me3", false),
    ("bound", false),
];

fn main() {
    if let Ok(case) = std::env::var(CHILD) {
        child(&case);
    }
    let filter: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with('-'))
        .collect();
    if !cfg!(all(target_os = "linux", target_arch = "x86_64")) {
        println!("realtime: SKIPPED: the seccomp filter of this test is written for Linux x86-64");
        return;
    }
    let exe = std::env::current_exe().expect("current_exe");
    let mut failed = Vec::new();
    let mut ran = 0;
    for (case, killed_on_purpose) in CASES {
        if !filter.is_empty() && !filter.iter().any(|f| case.contains(f.as_str())) {
            continue;
        }
        ran += 1;
        let tunables = match std::env::var("GLIBC_TUNABLES") {
            Ok(t) if !t.is_empty() => format!("{t}:glibc.malloc.mmap_threshold=0"),
            _ => "glibc.malloc.mmap_threshold=0".to_string(),
        };
        let out = std::process::Command::new(&exe)
            .env(CHILD, case)
            .env("GLIBC_TUNABLES", tunables)
            .output()
            .expect("spawn the child");
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        use std::os::unix::process::ExitStatusExt;
        let signal = out.status.signal();
        if out.status.code() == Some(SKIP) {
            println!(
                "realtime: SKIPPED: seccomp is not available here: {}",
                stdout.trim()
            );
            return;
        }
        let verdict = match (killed_on_purpose, signal) {
            (true, Some(libc::SIGSYS)) => Ok("killed by SIGSYS, as it must be".to_string()),
            (true, _) => Err(format!(
                "the canary was not killed ({:?}): the method does not see what it should",
                out.status
            )),
            (false, None) if out.status.success() && stdout.contains("ok ") => {
                Ok(stdout.trim().to_string())
            }
            (false, Some(libc::SIGSYS)) => Err(format!(
                "killed by SIGSYS: a system call (or a heap allocation) in the step path; \
                 last output: {}",
                stdout.trim()
            )),
            (false, _) => Err(format!("ended with {:?}: {}", out.status, stdout.trim())),
        };
        // The logger's lines of the setup (initialization messages) go to stderr.
        let logged = stderr.lines().filter(|l| l.starts_with("[log]")).count();
        match verdict {
            Ok(what) => {
                println!("realtime {case}: ok: {what} ({logged} log lines before the filter)")
            }
            Err(why) => {
                println!("realtime {case}: FAILED: {why}\n--- stderr:\n{stderr}");
                failed.push(case);
            }
        }
    }
    println!("realtime: {ran} case(s), {} failed", failed.len());
    if !failed.is_empty() {
        std::process::exit(1);
    }
}

// ---------------------------------------------------------------------------------------------
// The child

/// Messages the FMUs' loggers delivered.
static LOGGED: AtomicUsize = AtomicUsize::new(0);

/// `write(2)` of raw bytes: the only output a child makes under the filter.
fn put(fd: c_int, bytes: &[u8]) {
    // SAFETY: write(2) from a valid buffer of the given length.
    unsafe {
        libc::write(fd, bytes.as_ptr() as *const c_void, bytes.len());
    }
}

/// Format into a stack buffer and write it to stdout (no allocation: core::fmt into a slice).
macro_rules! say {
    ($($arg:tt)*) => {{
        let mut buf = [0u8; 256];
        let n = {
            let mut w: &mut [u8] = &mut buf;
            let _ = std::io::Write::write_fmt(&mut w, format_args!($($arg)*));
            256 - w.len()
        };
        put(1, &buf[..n]);
    }};
}

/// A status other than OK ends the child with a message (no panic: unwinding allocates).
fn ok(status: c_int, what: &str) {
    if status != 0 {
        say!("FAILED: {what} returned status {status}\n");
        // SAFETY: _exit ends the process at once.
        unsafe { libc::_exit(3) };
    }
}

unsafe fn log_message(message: *const c_char) {
    LOGGED.fetch_add(1, Ordering::Relaxed);
    put(2, b"[log] ");
    if !message.is_null() {
        put(2, CStr::from_ptr(message).to_bytes());
    }
    put(2, b"\n");
}

/// The FMI 2.0 logger (the fixed arguments only; a non-variadic callee is call-compatible on
/// x86-64 SysV, and the messages of this layer are already formatted).
unsafe extern "C" fn logger2(
    _env: *mut c_void,
    _name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    log_message(message);
}

/// The FMI 3.0 logger.
unsafe extern "C" fn logger3(
    _env: *mut c_void,
    _status: c_int,
    _category: *const c_char,
    message: *const c_char,
) {
    log_message(message);
}

/// Install the filter: allow write, exit and exit_group, kill the process on anything else.
/// Returns false (with errno's text on stdout) if the kernel refuses.
fn install_filter() -> bool {
    const AUDIT_ARCH_X86_64: u32 = 0xC000_003E;
    const LD_W_ABS: u16 = (libc::BPF_LD | libc::BPF_W | libc::BPF_ABS) as u16;
    const JEQ_K: u16 = (libc::BPF_JMP | libc::BPF_JEQ | libc::BPF_K) as u16;
    const RET_K: u16 = (libc::BPF_RET | libc::BPF_K) as u16;
    let stmt = |code: u16, k: u32| libc::sock_filter {
        code,
        jt: 0,
        jf: 0,
        k,
    };
    let jump = |k: u32, jt: u8, jf: u8| libc::sock_filter {
        code: JEQ_K,
        jt,
        jf,
        k,
    };
    // struct seccomp_data { int nr; __u32 arch; __u64 instruction_pointer; __u64 args[6]; }
    let program = [
        stmt(LD_W_ABS, 4), // arch
        jump(AUDIT_ARCH_X86_64, 1, 0),
        stmt(RET_K, libc::SECCOMP_RET_KILL_PROCESS),
        stmt(LD_W_ABS, 0), // nr
        jump(libc::SYS_write as u32, 3, 0),
        jump(libc::SYS_exit as u32, 2, 0),
        jump(libc::SYS_exit_group as u32, 1, 0),
        stmt(RET_K, libc::SECCOMP_RET_KILL_PROCESS),
        stmt(RET_K, libc::SECCOMP_RET_ALLOW),
    ];
    let prog = libc::sock_fprog {
        len: program.len() as u16,
        filter: program.as_ptr() as *mut libc::sock_filter,
    };
    // SAFETY: prctl with the documented arguments; `prog` outlives the call (the kernel copies
    // the program).
    unsafe {
        if libc::prctl(libc::PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0
            || libc::prctl(
                libc::PR_SET_SECCOMP,
                libc::SECCOMP_MODE_FILTER,
                &prog as *const libc::sock_fprog,
            ) != 0
        {
            let e = std::io::Error::last_os_error();
            say!("prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER): {e}\n");
            return false;
        }
    }
    true
}

fn child(case: &str) -> ! {
    let run: fn() -> (usize, f64) = match case {
        "canary-syscall" => || {
            filter_or_skip();
            // SAFETY: getpid has no preconditions.
            let pid = unsafe { libc::getpid() };
            (1, pid as f64)
        },
        "canary-alloc" => || {
            filter_or_skip();
            let v: Vec<u64> = std::hint::black_box(Vec::with_capacity(64));
            (v.capacity(), 0.0)
        },
        "cs2" => || loops::co_simulation(false),
        "cs3" => || loops::co_simulation(true),
        "me2" => || loops::model_exchange(false),
        "me3" => || loops::model_exchange(true),
        "bound" => loops::bound,
        _ => {
            say!("FAILED: unknown case\n");
            // SAFETY: _exit ends the process at once.
            unsafe { libc::_exit(2) }
        }
    };
    let (steps, value) = run();
    let what = if case == "bound" {
        "controller samples in one step"
    } else {
        "steps"
    };
    say!(
        "ok {case}: {steps} {what} under the filter, final value {value:.9}, {} log messages in the loop\n",
        LOGGED.load(Ordering::Relaxed)
    );
    // SAFETY: _exit ends the process at once (exit_group), without the runtime's clean-up.
    unsafe { libc::_exit(0) }
}

/// Install the filter or end the child with the skip status.
fn filter_or_skip() {
    if std::env::var_os("KNUCKLE_RT_NO_FILTER").is_some() {
        // for diagnosis under strace: mark the point and go on without the filter
        put(1, b"--- the filter would be installed here\n");
        return;
    }
    if !install_filter() {
        // SAFETY: _exit ends the process at once.
        unsafe { libc::_exit(SKIP) };
    }
    LOGGED.store(0, Ordering::Relaxed);
}

mod loops;
