//! Real-time setup where permitted: lock memory (mlockall) and run SCHED_FIFO; where the
//! system refuses, say so on stderr and go on.

/// Locks all memory and switches this thread to SCHED_FIFO at `priority`; returns a line per
/// step saying what was done or refused.
pub(crate) fn setup(priority: i32) -> Vec<String> {
    let mut notes = Vec::new();
    // SAFETY: plain syscalls with valid arguments.
    let r = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
    if r == 0 {
        notes.push("mlockall: memory locked".to_string());
    } else {
        notes.push(format!(
            "warning: mlockall refused ({}); pages may fault in the loop",
            std::io::Error::last_os_error()
        ));
    }
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: valid pointer; 0 = this thread.
    let r = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
    if r == 0 {
        notes.push(format!("SCHED_FIFO priority {priority}"));
    } else {
        notes.push(format!(
            "warning: SCHED_FIFO refused ({}); running SCHED_OTHER",
            std::io::Error::last_os_error()
        ));
    }
    // Prefault some stack so the first deep calls in the loop do not page-fault.
    let mut stack = [0u8; 256 * 1024];
    std::hint::black_box(&mut stack);
    notes
}
