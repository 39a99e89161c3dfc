//! A QEMU TCG plugin (plugin API v1, QEMU 7.2) that counts the guest
//! instructions executed between two marker functions, exactly.
//!
//! QEMU models no cycles and its Cortex-M boards have no DWT cycle counter;
//! `-icount` only paces the virtual clock. This plugin adds one inline
//! `counter += 1` to every translated instruction, and an execution callback
//! to the first instruction of each marker function. At the begin marker it
//! records the counter; at the end marker it writes the difference as one
//! decimal line to the output file, so the k-th line is the k-th
//! begin/end pair the firmware executed.
//!
//! Arguments (`-plugin libtauforge_insn_count.so,begin=0x…,end=0x…,out=FILE`):
//! `begin`, `end`: the markers' entry addresses (the ELF symbol values with
//! the Thumb bit cleared); `out`: the file to write. With
//! `range=0xSTART-0xEND` (one function's address range) each line gets a
//! second number: the instructions of that pair executed inside the range.
//!
//! A count includes the begin marker's own instructions and the call of the
//! end marker; the firmware measures an empty pair once and the script
//! subtracts it.

use qemu_plugin_sys::{
    qemu_info_t, qemu_plugin_cb_flags, qemu_plugin_id_t, qemu_plugin_insn_vaddr, qemu_plugin_op, qemu_plugin_outs,
    qemu_plugin_register_vcpu_insn_exec_cb, qemu_plugin_register_vcpu_insn_exec_inline,
    qemu_plugin_register_vcpu_tb_trans_cb, qemu_plugin_tb, qemu_plugin_tb_get_insn, qemu_plugin_tb_n_insns,
    QEMU_PLUGIN_VERSION,
};
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::fs::File;
use std::io::Write;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

/// The plugin API version this plugin was written against (QEMU checks it).
#[no_mangle]
pub static qemu_plugin_version: c_int = QEMU_PLUGIN_VERSION as c_int;

/// Instructions executed so far. The inline op is a plain (non-atomic) add
/// into this word, emitted by QEMU into the translated code; the boards are
/// single-core, so it is exact.
static mut COUNT: u64 = 0;
/// Instructions executed inside `range` so far.
static mut IN_RANGE: u64 = 0;
static RANGE: Mutex<Option<(u64, u64)>> = Mutex::new(None);
/// IN_RANGE at the last begin marker.
static STARTED_IN: AtomicU64 = AtomicU64::new(0);
static BEGIN: AtomicU64 = AtomicU64::new(u64::MAX);
static END: AtomicU64 = AtomicU64::new(u64::MAX);
/// COUNT at the last begin marker.
static STARTED: AtomicU64 = AtomicU64::new(0);
static OUT: Mutex<Option<File>> = Mutex::new(None);

fn count() -> (u64, u64) {
    // SAFETY: reads of the counter words; QEMU runs the one vCPU's code and
    // these callbacks on the same thread.
    unsafe {
        (
            core::ptr::addr_of!(COUNT).read_volatile(),
            core::ptr::addr_of!(IN_RANGE).read_volatile(),
        )
    }
}

unsafe extern "C" fn on_begin(_vcpu: c_uint, _data: *mut c_void) {
    let (n, r) = count();
    STARTED.store(n, Ordering::Relaxed);
    STARTED_IN.store(r, Ordering::Relaxed);
}

unsafe extern "C" fn on_end(_vcpu: c_uint, _data: *mut c_void) {
    let (n, r) = count();
    let n = n.wrapping_sub(STARTED.load(Ordering::Relaxed));
    let r = r.wrapping_sub(STARTED_IN.load(Ordering::Relaxed));
    let ranged = RANGE.lock().map(|g| g.is_some()).unwrap_or(false);
    if let Ok(mut out) = OUT.lock() {
        if let Some(f) = out.as_mut() {
            // One line per pair, written at once: the firmware may end QEMU
            // (semihosting exit) right after.
            let _ = if ranged {
                writeln!(f, "{n} {r}")
            } else {
                writeln!(f, "{n}")
            };
        }
    }
}

unsafe extern "C" fn on_translate(_id: qemu_plugin_id_t, tb: *mut qemu_plugin_tb) {
    let (begin, end) = (BEGIN.load(Ordering::Relaxed), END.load(Ordering::Relaxed));
    let range = RANGE.lock().ok().and_then(|g| *g);
    for i in 0..qemu_plugin_tb_n_insns(tb) {
        let insn = qemu_plugin_tb_get_insn(tb, i);
        qemu_plugin_register_vcpu_insn_exec_inline(
            insn,
            qemu_plugin_op::QEMU_PLUGIN_INLINE_ADD_U64,
            core::ptr::addr_of_mut!(COUNT).cast(),
            1,
        );
        let va = qemu_plugin_insn_vaddr(insn);
        if range.is_some_and(|(lo, hi)| (lo..hi).contains(&va)) {
            qemu_plugin_register_vcpu_insn_exec_inline(
                insn,
                qemu_plugin_op::QEMU_PLUGIN_INLINE_ADD_U64,
                core::ptr::addr_of_mut!(IN_RANGE).cast(),
                1,
            );
        }
        let cb: unsafe extern "C" fn(c_uint, *mut c_void) = if va == begin {
            on_begin
        } else if va == end {
            on_end
        } else {
            continue;
        };
        qemu_plugin_register_vcpu_insn_exec_cb(
            insn,
            Some(cb),
            qemu_plugin_cb_flags::QEMU_PLUGIN_CB_NO_REGS,
            core::ptr::null_mut(),
        );
    }
}

fn say(msg: &str) {
    if let Ok(s) = CString::new(msg) {
        // SAFETY: a NUL-terminated string that outlives the call.
        unsafe { qemu_plugin_outs(s.as_ptr()) };
    }
}

fn parse_addr(s: &str) -> Option<u64> {
    let hex = s.strip_prefix("0x")?;
    // Thumb function symbols carry bit 0; instructions are at even addresses.
    u64::from_str_radix(hex, 16).ok().map(|a| a & !1)
}

/// Entry point QEMU calls after loading the plugin; non-zero refuses to load.
///
/// # Safety
/// Called by QEMU with `argc` valid C strings in `argv`.
#[no_mangle]
pub unsafe extern "C" fn qemu_plugin_install(
    id: qemu_plugin_id_t,
    _info: *const qemu_info_t,
    argc: c_int,
    argv: *mut *mut c_char,
) -> c_int {
    let mut out = None;
    for i in 0..usize::try_from(argc).unwrap_or(0) {
        let arg = CStr::from_ptr(*argv.add(i)).to_string_lossy().into_owned();
        let (key, value) = arg.split_once('=').unwrap_or((&arg, ""));
        let slot = match key {
            "begin" => &BEGIN,
            "end" => &END,
            "out" => {
                out = Some(value.to_string());
                continue;
            }
            "range" => {
                let parsed = value
                    .split_once('-')
                    .and_then(|(a, b)| Some((parse_addr(a)?, parse_addr(b)?)));
                match parsed {
                    Some(r) => *RANGE.lock().unwrap_or_else(|e| e.into_inner()) = Some(r),
                    None => {
                        say(&format!("tauforge-insn-count: range={value}: expected 0xSTART-0xEND\n"));
                        return 1;
                    }
                }
                continue;
            }
            _ => {
                say(&format!("tauforge-insn-count: unknown argument {arg}\n"));
                return 1;
            }
        };
        match parse_addr(value) {
            Some(a) => slot.store(a, Ordering::Relaxed),
            None => {
                say(&format!(
                    "tauforge-insn-count: {key}={value}: expected a hex address 0x…\n"
                ));
                return 1;
            }
        }
    }
    if BEGIN.load(Ordering::Relaxed) == u64::MAX || END.load(Ordering::Relaxed) == u64::MAX {
        say("tauforge-insn-count: need begin=0x… and end=0x…\n");
        return 1;
    }
    let Some(path) = out else {
        say("tauforge-insn-count: need out=FILE\n");
        return 1;
    };
    match File::create(&path) {
        Ok(f) => *OUT.lock().unwrap_or_else(|e| e.into_inner()) = Some(f),
        Err(e) => {
            say(&format!("tauforge-insn-count: {path}: {e}\n"));
            return 1;
        }
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, Some(on_translate));
    0
}
