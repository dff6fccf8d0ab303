//! A hostile master: drives the exported FMI 2.0 Co-Simulation entry points in-process with
//! calls out of order, null and dangling pointers, unknown value references, wrong types,
//! non-finite and absurd values, odd strings, a missing logger, misused and corrupted FMU
//! states (part A, deterministic), and random call sequences checked against a model of the
//! standard's state machine (part B, proptest).
//!
//! Every test has its own logger environment (a `Log` reached through
//! `componentEnvironment`), so the tests share no mutable state and run in parallel.
//!
//! Part B runs 200 sequences from a fixed seed, so a run is reproducible; `HOSTILE_SEED=<n>`
//! (or `HOSTILE_SEED=random`) and `PROPTEST_CASES=<n>` explore further. The last tests of
//! part A pin bugs the random sequences found (fixed in 32fb05b).

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::sync::Mutex;

use tether::fmi::functions::*;
use tether::fmi::types::*;
use tether::model_description::guid;
use tether::variables::Vr;

// ---------------------------------------------------------------------------------------------
// Logger
// ---------------------------------------------------------------------------------------------

/// One message the FMU sent to the logger callback.
#[derive(Clone, Debug)]
struct Entry {
    instance: String,
    status: c_int,
    category: String,
    /// The message with the printf escape "%%" undone.
    message: String,
    /// The message as the FMU passed it (a printf format string).
    raw: String,
}

/// The per-test logger environment.
#[derive(Default)]
struct Log {
    entries: Mutex<Vec<Entry>>,
}

/// Reads a C string the FMU handed to the logger (empty for null).
fn text(ptr: *const c_char) -> String {
    if ptr.is_null() {
        return String::new();
    }
    // SAFETY: the FMU passes NUL-terminated strings that live across the callback.
    unsafe { CStr::from_ptr(ptr) }
        .to_string_lossy()
        .into_owned()
}

/// The logger, without the variadic tail (stable Rust cannot define variadic functions).
type FixedLogger = extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);
/// The standard's variadic logger type.
type VariadicLogger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

extern "C" fn record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: every test passes a pointer to a `Log` that outlives its instances.
    let log = unsafe { &*(env as *const Log) };
    let raw = text(message);
    let entry = Entry {
        instance: text(instance),
        status,
        category: text(category),
        // The message is a printf format string; the FMU escapes '%' as "%%".
        message: raw.replace("%%", "%"),
        raw,
    };
    log.entries
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push(entry);
}

fn logger() -> fmi2CallbackLogger {
    // SAFETY: on x86-64 System V (and AArch64 Linux) a call through a variadic function
    // pointer with no variadic arguments passes the fixed arguments exactly as a call of the
    // non-variadic function would. The FMU passes no extra arguments: its messages are
    // preformatted with '%' escaped.
    Some(unsafe { std::mem::transmute::<FixedLogger, VariadicLogger>(record as FixedLogger) })
}

impl Log {
    fn callbacks(&self) -> fmi2CallbackFunctions {
        fmi2CallbackFunctions {
            logger: logger(),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: self as *const Log as *mut c_void,
        }
    }

    fn entries(&self) -> Vec<Entry> {
        self.entries
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    fn len(&self) -> usize {
        self.entries.lock().unwrap_or_else(|e| e.into_inner()).len()
    }

    fn dump(&self) -> String {
        self.entries()
            .iter()
            .map(|e| {
                format!(
                    "  [{}] status {} {}: {}",
                    e.instance, e.status, e.category, e.message
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The entries from index `from` on.
    fn since(&self, from: usize) -> Vec<Entry> {
        let entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        entries.get(from..).unwrap_or_default().to_vec()
    }

    /// The first entry at or after index `from` with `status` whose message holds every one
    /// of `parts`.
    fn find(&self, from: usize, status: c_int, parts: &[&str]) -> Option<Entry> {
        self.since(from)
            .into_iter()
            .find(|e| e.status == status && parts.iter().all(|p| e.message.contains(p)))
    }

    /// Asserts such an entry exists (from index `from`) and returns it.
    #[track_caller]
    fn expect(&self, from: usize, status: c_int, parts: &[&str]) -> Entry {
        match self.find(from, status, parts) {
            Some(e) => e,
            None => panic!(
                "no log entry with status {status} containing {parts:?} after entry {from}; log:\n{}",
                self.dump()
            ),
        }
    }

    /// The entries from index `from` on, one a line.
    fn dump_since(&self, from: usize) -> String {
        self.since(from)
            .iter()
            .map(|e| format!("  status {}: {}", e.status, e.message))
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// Asserts that no entry from index `from` on reports a caught panic, and that every
    /// message is a printf format string without conversions (each '%' doubled).
    #[track_caller]
    fn sane_since(&self, from: usize) {
        for e in self.since(from) {
            assert!(
                !e.message.contains("internal error (panic"),
                "the FMU caught a panic: {}\nlog:\n{}",
                e.message,
                self.dump()
            );
            assert!(
                printf_safe(&e.raw),
                "a message is not a safe printf format: {:?}",
                e.raw
            );
        }
    }

    #[track_caller]
    fn sane(&self) {
        self.sane_since(0);
    }
}

/// True if every '%' in `format` is part of a "%%" escape.
fn printf_safe(format: &str) -> bool {
    let mut chars = format.chars();
    while let Some(c) = chars.next() {
        if c == '%' && chars.next() != Some('%') {
            return false;
        }
    }
    true
}

// ---------------------------------------------------------------------------------------------
// Instances
// ---------------------------------------------------------------------------------------------

fn guid_c() -> CString {
    CString::new(guid()).expect("a GUID has no NUL")
}

/// The callback structure of a logger-less master.
fn quiet_callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// The raw fmi2Instantiate call.
fn instantiate(
    name: &CStr,
    guid: &CStr,
    resources: &CStr,
    callbacks: &fmi2CallbackFunctions,
    logging_on: bool,
) -> fmi2Component {
    // SAFETY: every pointer is valid for the duration of the call.
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            FMI2_COSIMULATION,
            guid.as_ptr(),
            resources.as_ptr(),
            callbacks,
            FMI2_FALSE,
            if logging_on { FMI2_TRUE } else { FMI2_FALSE },
        )
    }
}

/// An instance with its callback structure (kept alive until fmi2FreeInstance, as the
/// standard requires) and its log; freed on drop.
struct Fmu<'a> {
    c: fmi2Component,
    log: &'a Log,
    _callbacks: Box<fmi2CallbackFunctions>,
}

impl Drop for Fmu<'_> {
    fn drop(&mut self) {
        // SAFETY: `c` is a live instance, freed exactly once here.
        unsafe { fmi2FreeInstance(self.c) };
    }
}

/// Value references as the C boundary sees them.
fn vr(v: Vr) -> fmi2ValueReference {
    v as fmi2ValueReference
}

impl<'a> Fmu<'a> {
    #[track_caller]
    fn new(log: &'a Log, name: &str) -> Self {
        let callbacks = Box::new(log.callbacks());
        let name = CString::new(name).expect("no NUL");
        let c = instantiate(
            &name,
            &guid_c(),
            c"file:///nonexistent/resources",
            &callbacks,
            false,
        );
        assert!(
            !c.is_null(),
            "fmi2Instantiate refused a valid call; log:\n{}",
            log.dump()
        );
        Fmu {
            c,
            log,
            _callbacks: callbacks,
        }
    }

    fn setup(&self, start: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2SetupExperiment(self.c, FMI2_FALSE, 0.0, start, FMI2_FALSE, 0.0) }
    }
    fn enter_init(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2EnterInitializationMode(self.c) }
    }
    fn exit_init(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2ExitInitializationMode(self.c) }
    }
    fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2DoStep(self.c, t, h, FMI2_TRUE) }
    }
    fn terminate(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2Terminate(self.c) }
    }
    fn reset(&self) -> fmi2Status {
        // SAFETY: live instance.
        unsafe { fmi2Reset(self.c) }
    }

    fn set_real_raw(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn set_real(&self, pairs: &[(Vr, f64)]) -> fmi2Status {
        let (vrs, values): (Vec<_>, Vec<_>) = pairs.iter().map(|&(v, x)| (vr(v), x)).unzip();
        self.set_real_raw(&vrs, &values)
    }
    fn get_real_raw(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays hold vrs.len() elements.
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }
    /// Reads one Real, asserting fmi2OK.
    #[track_caller]
    fn real(&self, v: Vr) -> f64 {
        let (s, out) = self.get_real_raw(&[vr(v)]);
        assert_eq!(
            s,
            FMI2_OK,
            "fmi2GetReal({v:?}) failed; log:\n{}",
            self.log.dump()
        );
        out[0]
    }
    #[track_caller]
    fn reals(&self, vs: &[Vr]) -> Vec<f64> {
        let vrs: Vec<_> = vs.iter().map(|&v| vr(v)).collect();
        let (s, out) = self.get_real_raw(&vrs);
        assert_eq!(
            s,
            FMI2_OK,
            "fmi2GetReal({vs:?}) failed; log:\n{}",
            self.log.dump()
        );
        out
    }

    fn set_integer_raw(&self, vrs: &[fmi2ValueReference], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn set_integer(&self, pairs: &[(Vr, i32)]) -> fmi2Status {
        let (vrs, values): (Vec<_>, Vec<_>) = pairs.iter().map(|&(v, x)| (vr(v), x)).unzip();
        self.set_integer_raw(&vrs, &values)
    }
    fn get_integer_raw(&self, v: fmi2ValueReference) -> (fmi2Status, i32) {
        let mut out = i32::MIN;
        // SAFETY: one value reference, one output.
        let s = unsafe { fmi2GetInteger(self.c, &v, 1, &mut out) };
        (s, out)
    }
    #[track_caller]
    fn integer(&self, v: Vr) -> i32 {
        let (s, x) = self.get_integer_raw(vr(v));
        assert_eq!(
            s,
            FMI2_OK,
            "fmi2GetInteger({v:?}) failed; log:\n{}",
            self.log.dump()
        );
        x
    }
    fn set_boolean_raw(&self, vrs: &[fmi2ValueReference], values: &[fmi2Boolean]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold vrs.len() elements.
        unsafe { fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    fn get_boolean_raw(&self, v: fmi2ValueReference) -> (fmi2Status, fmi2Boolean) {
        let mut out = -7;
        // SAFETY: one value reference, one output.
        let s = unsafe { fmi2GetBoolean(self.c, &v, 1, &mut out) };
        (s, out)
    }

    fn get_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `state` is a valid pointer slot.
        unsafe { fmi2GetFMUstate(self.c, state) }
    }
    fn set_state(&self, state: fmi2FMUstate) -> fmi2Status {
        // SAFETY: live instance; the FMU must check `state` itself.
        unsafe { fmi2SetFMUstate(self.c, state) }
    }
    fn free_state(&self, state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `state` is a valid pointer slot.
        unsafe { fmi2FreeFMUstate(self.c, state) }
    }
    /// Serializes a state of this instance, asserting success.
    #[track_caller]
    fn serialize(&self, state: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: live instance, writable size.
        let s = unsafe { fmi2SerializedFMUstateSize(self.c, state, &mut size) };
        assert_eq!(s, FMI2_OK, "log:\n{}", self.log.dump());
        let mut bytes = vec![0u8; size];
        // SAFETY: `bytes` has `size` writable bytes.
        let s = unsafe {
            fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr() as *mut fmi2Byte, size)
        };
        assert_eq!(s, FMI2_OK, "log:\n{}", self.log.dump());
        bytes
    }
    fn deserialize(&self, bytes: &[u8], state: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `bytes` has bytes.len() readable bytes, `state` is a writable slot.
        unsafe {
            fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                state,
            )
        }
    }
}

/// How far `at_stage` drives a fresh instance.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Stage {
    Instantiated,
    Initialization,
    StepComplete,
    Terminated,
}

/// A fresh instance (10 segments for speed, airship at 3000 m) driven to `stage`.
#[track_caller]
fn at_stage<'a>(log: &'a Log, stage: Stage) -> Fmu<'a> {
    let fmu = Fmu::new(log, "hostile");
    assert_eq!(fmu.set_integer(&[(Vr::TetherSegments, 10)]), FMI2_OK);
    if stage == Stage::Instantiated {
        return fmu;
    }
    assert_eq!(fmu.setup(0.0), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.set_real(&[(Vr::AirshipZ, 3000.0)]), FMI2_OK);
    if stage == Stage::Initialization {
        return fmu;
    }
    assert_eq!(fmu.exit_init(), FMI2_OK, "log:\n{}", log.dump());
    if stage == Stage::Terminated {
        assert_eq!(fmu.step(0.0, 0.1), FMI2_OK, "log:\n{}", log.dump());
        assert_eq!(fmu.terminate(), FMI2_OK);
    }
    fmu
}

/// After an fmi2Error: the instance is in the Error state (a step is refused as an illegal
/// call), and fmi2Reset brings it back to a usable Instantiated state.
#[track_caller]
fn assert_error_state_then_reset(fmu: &Fmu) {
    let before = fmu.log.len();
    assert_eq!(fmu.step(0.0, 0.1), FMI2_ERROR, "log:\n{}", fmu.log.dump());
    fmu.log
        .expect(before, FMI2_ERROR, &["fmi2DoStep", "illegal call sequence"]);
    assert_eq!(fmu.reset(), FMI2_OK, "log:\n{}", fmu.log.dump());
    assert_eq!(fmu.set_integer(&[(Vr::TetherSegments, 5)]), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.exit_init(), FMI2_OK, "log:\n{}", fmu.log.dump());
    assert_eq!(fmu.step(0.0, 0.1), FMI2_OK, "log:\n{}", fmu.log.dump());
    fmu.log.sane();
}

/// Asserts `status` is fmi2Error with a new log line (from index `before`) of that status
/// naming `function` and every one of `parts`; returns that line.
#[track_caller]
fn check_refusal(
    fmu: &Fmu,
    before: usize,
    status: fmi2Status,
    function: &str,
    parts: &[&str],
) -> Entry {
    assert_eq!(
        status,
        FMI2_ERROR,
        "{function} {parts:?}: expected fmi2Error; log:\n{}",
        fmu.log.dump()
    );
    let mut all = vec![function];
    all.extend_from_slice(parts);
    let e = fmu.log.expect(before, FMI2_ERROR, &all);
    assert_eq!(e.category, "logStatusError");
    assert_eq!(e.instance, "hostile");
    fmu.log.sane();
    e
}

/// [`check_refusal`], then the Error state and the recovery by fmi2Reset.
#[track_caller]
fn refused(fmu: &Fmu, before: usize, status: fmi2Status, function: &str, parts: &[&str]) {
    check_refusal(fmu, before, status, function, parts);
    assert_error_state_then_reset(fmu);
}

// ---------------------------------------------------------------------------------------------
// A. Calls out of order
// ---------------------------------------------------------------------------------------------

#[test]
fn do_step_before_initialization() {
    for stage in [Stage::Instantiated, Stage::Initialization] {
        let log = Log::default();
        let fmu = at_stage(&log, stage);
        let before = log.len();
        let s = fmu.step(0.0, 0.1);
        refused(&fmu, before, s, "fmi2DoStep", &["illegal call sequence"]);
    }
}

#[test]
fn exit_initialization_twice() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    let before = log.len();
    let s = fmu.exit_init();
    refused(
        &fmu,
        before,
        s,
        "fmi2ExitInitializationMode",
        &["illegal call sequence", "StepComplete"],
    );
}

#[test]
fn enter_initialization_twice() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Initialization);
    let before = log.len();
    let s = fmu.enter_init();
    refused(
        &fmu,
        before,
        s,
        "fmi2EnterInitializationMode",
        &["illegal call sequence", "InitializationMode"],
    );
}

#[test]
fn setup_experiment_after_initialization() {
    for stage in [
        Stage::Initialization,
        Stage::StepComplete,
        Stage::Terminated,
    ] {
        let log = Log::default();
        let fmu = at_stage(&log, stage);
        let before = log.len();
        let s = fmu.setup(0.0);
        refused(
            &fmu,
            before,
            s,
            "fmi2SetupExperiment",
            &["illegal call sequence"],
        );
    }
}

#[test]
fn terminate_twice() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Terminated);
    let before = log.len();
    let s = fmu.terminate();
    refused(
        &fmu,
        before,
        s,
        "fmi2Terminate",
        &["illegal call sequence", "Terminated"],
    );
}

#[test]
fn terminate_before_initialization_is_done() {
    for stage in [Stage::Instantiated, Stage::Initialization] {
        let log = Log::default();
        let fmu = at_stage(&log, stage);
        let before = log.len();
        let s = fmu.terminate();
        refused(&fmu, before, s, "fmi2Terminate", &["illegal call sequence"]);
    }
}

#[test]
fn getters_in_instantiated() {
    type Get = fn(fmi2Component) -> fmi2Status;
    // SAFETY (all closures): `c` is a live instance and every pointer is valid.
    let cases: &[(&str, Get)] = &[
        ("fmi2GetReal", |c| unsafe {
            let mut x = 0.0;
            fmi2GetReal(c, &vr(Vr::BodyMass), 1, &mut x)
        }),
        ("fmi2GetInteger", |c| unsafe {
            let mut x = 0;
            fmi2GetInteger(c, &vr(Vr::TetherSegments), 1, &mut x)
        }),
        ("fmi2GetBoolean", |c| unsafe {
            let mut x = 0;
            fmi2GetBoolean(c, &vr(Vr::ModelPlanar), 1, &mut x)
        }),
        ("fmi2GetRealOutputDerivatives", |c| unsafe {
            let mut x = 0.0;
            fmi2GetRealOutputDerivatives(c, &vr(Vr::TopFz), 1, &1, &mut x)
        }),
        ("fmi2GetDirectionalDerivative", |c| unsafe {
            let mut x = 0.0;
            fmi2GetDirectionalDerivative(c, &vr(Vr::TopFz), 1, &vr(Vr::AirshipAz), 1, &1.0, &mut x)
        }),
        ("fmi2GetRealStatus", |c| unsafe {
            let mut x = 0.0;
            fmi2GetRealStatus(c, 2, &mut x)
        }),
    ];
    for &(function, call) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::Instantiated);
        let before = log.len();
        let s = call(fmu.c);
        refused(
            &fmu,
            before,
            s,
            function,
            &["illegal call sequence", "Instantiated"],
        );
    }
}

#[test]
fn output_derivatives_in_initialization_mode() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Initialization);
    let before = log.len();
    let mut x = 0.0;
    // SAFETY: live instance, one-element arrays.
    let s = unsafe { fmi2GetRealOutputDerivatives(fmu.c, &vr(Vr::TopFz), 1, &1, &mut x) };
    refused(
        &fmu,
        before,
        s,
        "fmi2GetRealOutputDerivatives",
        &["illegal call sequence"],
    );
}

/// Every Real output answers fmi2GetRealOutputDerivatives after a step (the mean top force,
/// a discrete output, with 0: it changes only when a step ends).
#[test]
fn output_derivatives_of_every_real_output() {
    use tether::variables::{Causality, Type, VARIABLES};
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    for v in VARIABLES {
        if v.causality != Causality::Output || v.ty != Type::Real {
            continue;
        }
        let mut x = f64::NAN;
        // SAFETY: live instance, one-element arrays.
        let s = unsafe { fmi2GetRealOutputDerivatives(fmu.c, &vr(v.vr), 1, &1, &mut x) };
        assert_eq!(s, FMI2_OK, "{}; log:\n{}", v.name, log.dump());
        assert!(x.is_finite(), "{}: {x}", v.name);
        if v.name.starts_with("top.mean_") {
            assert_eq!(x, 0.0, "{}", v.name);
        }
    }
}

#[test]
fn do_step_and_set_after_terminate() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Terminated);
    let before = log.len();
    let s = fmu.step(0.1, 0.1);
    refused(&fmu, before, s, "fmi2DoStep", &["illegal call sequence"]);

    let log = Log::default();
    let fmu = at_stage(&log, Stage::Terminated);
    let before = log.len();
    let s = fmu.set_real(&[(Vr::WindVx, 1.0)]);
    refused(&fmu, before, s, "fmi2SetReal", &["illegal call sequence"]);
    // Reading is still allowed after fmi2Terminate.
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Terminated);
    assert!(fmu.real(Vr::TopTension).is_finite());
}

#[test]
fn cancel_step_is_never_legal() {
    for stage in [
        Stage::Instantiated,
        Stage::Initialization,
        Stage::StepComplete,
        Stage::Terminated,
    ] {
        let log = Log::default();
        let fmu = at_stage(&log, stage);
        let before = log.len();
        // SAFETY: live instance.
        let s = unsafe { fmi2CancelStep(fmu.c) };
        refused(
            &fmu,
            before,
            s,
            "fmi2CancelStep",
            &["illegal call sequence"],
        );
    }
}

#[test]
fn the_error_state_refuses_all_but_reads_reset_and_states() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    assert_eq!(fmu.set_real(&[(Vr::WindVx, 2.0)]), FMI2_OK);
    let (s, _) = fmu.get_real_raw(&[9999]);
    assert_eq!(s, FMI2_ERROR);
    // Refused in Error.
    let calls: [(&str, Call); 7] = [
        ("fmi2DoStep", |f| f.step(0.0, 0.1)),
        ("fmi2SetReal", |f| f.set_real(&[(Vr::WindVx, 1.0)])),
        ("fmi2SetInteger", |f| f.set_integer(&[(Vr::InitMode, 1)])),
        ("fmi2Terminate", |f| f.terminate()),
        ("fmi2EnterInitializationMode", |f| f.enter_init()),
        ("fmi2ExitInitializationMode", |f| f.exit_init()),
        ("fmi2SetupExperiment", |f| f.setup(0.0)),
    ];
    for (function, call) in calls {
        let before = log.len();
        assert_eq!(call(&fmu), FMI2_ERROR, "{function} in Error");
        log.expect(
            before,
            FMI2_ERROR,
            &[function, "illegal call sequence", "Error"],
        );
    }
    // Allowed in Error: reads and FMU states.
    assert_eq!(fmu.real(Vr::WindVx), 2.0);
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(fmu.get_state(&mut state), FMI2_OK);
    assert_eq!(fmu.set_state(state), FMI2_OK);
    assert_eq!(fmu.free_state(&mut state), FMI2_OK);
    assert_error_state_then_reset(&fmu);
}

#[test]
fn null_component_everywhere() {
    let z: fmi2Component = std::ptr::null_mut();
    let mut x = 0.0;
    let mut i = 0;
    let mut b = 0;
    let mut st: fmi2Status = 0;
    let mut s: fmi2String = std::ptr::null();
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0usize;
    let mut byte: fmi2Byte = 0;
    let v = 0;
    // SAFETY: the FMU must check the null component before using it; all else is valid.
    unsafe {
        assert_eq!(fmi2GetInteger(z, &v, 1, &mut i), FMI2_ERROR);
        assert_eq!(fmi2GetBoolean(z, &v, 1, &mut b), FMI2_ERROR);
        assert_eq!(fmi2GetString(z, &v, 1, &mut s), FMI2_ERROR);
        assert_eq!(fmi2SetInteger(z, &v, 1, &i), FMI2_ERROR);
        assert_eq!(fmi2SetBoolean(z, &v, 1, &b), FMI2_ERROR);
        assert_eq!(fmi2SetString(z, &v, 1, &s), FMI2_ERROR);
        assert_eq!(fmi2SerializedFMUstateSize(z, state, &mut size), FMI2_ERROR);
        assert_eq!(fmi2SerializeFMUstate(z, state, &mut byte, 1), FMI2_ERROR);
        assert_eq!(fmi2DeSerializeFMUstate(z, &byte, 1, &mut state), FMI2_ERROR);
        assert_eq!(
            fmi2GetDirectionalDerivative(z, &v, 1, &v, 1, &x, &mut x),
            FMI2_ERROR
        );
        assert_eq!(fmi2SetRealInputDerivatives(z, &v, 1, &1, &x), FMI2_ERROR);
        assert_eq!(
            fmi2GetRealOutputDerivatives(z, &v, 1, &1, &mut x),
            FMI2_ERROR
        );
        assert_eq!(fmi2GetStatus(z, 0, &mut st), FMI2_ERROR);
        assert_eq!(fmi2GetIntegerStatus(z, 0, &mut i), FMI2_ERROR);
        assert_eq!(fmi2GetBooleanStatus(z, 3, &mut b), FMI2_ERROR);
        assert_eq!(fmi2GetStringStatus(z, 0, &mut s), FMI2_ERROR);
    }
    assert!(state.is_null() && size == 0 && byte == 0 && s.is_null());
}

// ---------------------------------------------------------------------------------------------
// A. Null pointers and counts
// ---------------------------------------------------------------------------------------------

#[test]
fn null_arrays_with_zero_count_are_ok() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    let c = fmu.c;
    let nv = std::ptr::null::<fmi2ValueReference>();
    let nr = std::ptr::null_mut::<f64>();
    let ni = std::ptr::null_mut::<i32>();
    // SAFETY: with a count of zero nothing may be read or written.
    unsafe {
        for (function, s) in [
            ("fmi2GetReal", fmi2GetReal(c, nv, 0, nr)),
            ("fmi2SetReal", fmi2SetReal(c, nv, 0, nr)),
            ("fmi2GetInteger", fmi2GetInteger(c, nv, 0, ni)),
            ("fmi2SetInteger", fmi2SetInteger(c, nv, 0, ni)),
            ("fmi2GetBoolean", fmi2GetBoolean(c, nv, 0, ni)),
            ("fmi2SetBoolean", fmi2SetBoolean(c, nv, 0, ni)),
            (
                "fmi2GetString",
                fmi2GetString(c, nv, 0, std::ptr::null_mut()),
            ),
            ("fmi2SetString", fmi2SetString(c, nv, 0, std::ptr::null())),
            (
                "fmi2SetRealInputDerivatives",
                fmi2SetRealInputDerivatives(c, nv, 0, ni, nr),
            ),
            (
                "fmi2GetRealOutputDerivatives",
                fmi2GetRealOutputDerivatives(c, nv, 0, ni, nr),
            ),
            (
                "fmi2GetDirectionalDerivative",
                fmi2GetDirectionalDerivative(c, nv, 0, nv, 0, nr, nr),
            ),
            (
                "fmi2SetDebugLogging",
                fmi2SetDebugLogging(c, FMI2_FALSE, 0, std::ptr::null()),
            ),
        ] {
            assert_eq!(s, FMI2_OK, "{function} with nulls and count 0");
        }
    }
    assert!(
        log.entries().iter().all(|e| e.status == FMI2_OK),
        "log:\n{}",
        log.dump()
    );
    // Still stepping.
    assert_eq!(fmu.step(0.0, 0.1), FMI2_OK);
}

type Call = fn(&Fmu) -> fmi2Status;
/// A call that captures its arguments.
type DynCall<'a> = &'a dyn Fn(&Fmu) -> fmi2Status;

/// Null arrays.
const NV: *const fmi2ValueReference = std::ptr::null();
const NR: *mut f64 = std::ptr::null_mut();
const NI: *mut i32 = std::ptr::null_mut();

/// A live FMU state of `fmu` (leaked into the instance: fmi2FreeInstance frees it).
fn some_state(fmu: &Fmu) -> fmi2FMUstate {
    let mut state: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(fmu.get_state(&mut state), FMI2_OK);
    state
}

#[test]
fn null_arrays_with_a_count_are_refused() {
    // (stage, function, argument named in the message, call)
    // SAFETY (all closures): every non-null pointer is valid for the count; the FMU must
    // check the null ones before any access.
    let cases: &[(Stage, &str, &str, Call)] = &[
        (Stage::StepComplete, "fmi2GetReal", "vr[]", |f| unsafe {
            fmi2GetReal(f.c, NV, 3, [0.0; 3].as_mut_ptr())
        }),
        (Stage::StepComplete, "fmi2GetReal", "value[]", |f| unsafe {
            fmi2GetReal(f.c, [0, 1, 2].as_ptr(), 3, NR)
        }),
        (Stage::StepComplete, "fmi2GetInteger", "vr[]", |f| unsafe {
            fmi2GetInteger(f.c, NV, 1, &mut 0)
        }),
        (
            Stage::StepComplete,
            "fmi2GetInteger",
            "value[]",
            |f| unsafe { fmi2GetInteger(f.c, &vr(Vr::TetherSegments), 1, NI) },
        ),
        (Stage::StepComplete, "fmi2GetBoolean", "vr[]", |f| unsafe {
            fmi2GetBoolean(f.c, NV, 1, &mut 0)
        }),
        (
            Stage::StepComplete,
            "fmi2GetBoolean",
            "value[]",
            |f| unsafe { fmi2GetBoolean(f.c, &vr(Vr::ModelPlanar), 1, NI) },
        ),
        (Stage::StepComplete, "fmi2GetString", "vr[]", |f| unsafe {
            fmi2GetString(f.c, NV, 1, &mut std::ptr::null())
        }),
        (
            Stage::StepComplete,
            "fmi2GetString",
            "value[]",
            |f| unsafe { fmi2GetString(f.c, &0, 1, std::ptr::null_mut()) },
        ),
        (Stage::Initialization, "fmi2SetReal", "vr[]", |f| unsafe {
            fmi2SetReal(f.c, NV, 2, [1.0, 2.0].as_ptr())
        }),
        (Stage::StepComplete, "fmi2SetReal", "value[]", |f| unsafe {
            fmi2SetReal(f.c, &vr(Vr::WindVx), 1, NR)
        }),
        (Stage::Instantiated, "fmi2SetInteger", "vr[]", |f| unsafe {
            fmi2SetInteger(f.c, NV, 1, &5)
        }),
        (
            Stage::Instantiated,
            "fmi2SetInteger",
            "value[]",
            |f| unsafe { fmi2SetInteger(f.c, &vr(Vr::TetherSegments), 1, NI) },
        ),
        (
            Stage::Initialization,
            "fmi2SetBoolean",
            "vr[]",
            |f| unsafe { fmi2SetBoolean(f.c, NV, 1, &FMI2_TRUE) },
        ),
        (
            Stage::Initialization,
            "fmi2SetBoolean",
            "value[]",
            |f| unsafe { fmi2SetBoolean(f.c, &vr(Vr::ModelPlanar), 1, NI) },
        ),
        (Stage::StepComplete, "fmi2SetString", "vr[]", |f| unsafe {
            fmi2SetString(f.c, NV, 1, &c"x".as_ptr())
        }),
        (
            Stage::StepComplete,
            "fmi2SetString",
            "value[]",
            |f| unsafe { fmi2SetString(f.c, &0, 1, std::ptr::null()) },
        ),
        (
            Stage::StepComplete,
            "fmi2SetRealInputDerivatives",
            "vr[]",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, NV, 1, &1, &1.0) },
        ),
        (
            Stage::StepComplete,
            "fmi2SetRealInputDerivatives",
            "order[]",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &vr(Vr::AirshipAx), 1, NI, &1.0) },
        ),
        (
            Stage::StepComplete,
            "fmi2SetRealInputDerivatives",
            "value[]",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &vr(Vr::AirshipAx), 1, &1, NR) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetRealOutputDerivatives",
            "vr[]",
            |f| unsafe { fmi2GetRealOutputDerivatives(f.c, NV, 1, &1, &mut 0.0) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetRealOutputDerivatives",
            "order[]",
            |f| unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(Vr::TopFz), 1, NI, &mut 0.0) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetRealOutputDerivatives",
            "value[]",
            |f| unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(Vr::TopFz), 1, &1, NR) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetDirectionalDerivative",
            "vUnknown_ref[]",
            |f| unsafe {
                fmi2GetDirectionalDerivative(f.c, NV, 1, &vr(Vr::AirshipAx), 1, &1.0, &mut 0.0)
            },
        ),
        (
            Stage::StepComplete,
            "fmi2GetDirectionalDerivative",
            "vKnown_ref[]",
            |f| unsafe {
                fmi2GetDirectionalDerivative(f.c, &vr(Vr::TopFz), 1, NV, 1, &1.0, &mut 0.0)
            },
        ),
        (
            Stage::StepComplete,
            "fmi2GetDirectionalDerivative",
            "dvKnown[]",
            |f| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    &vr(Vr::TopFz),
                    1,
                    &vr(Vr::AirshipAx),
                    1,
                    NR,
                    &mut 0.0,
                )
            },
        ),
        (
            Stage::StepComplete,
            "fmi2GetDirectionalDerivative",
            "dvUnknown[]",
            |f| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    &vr(Vr::TopFz),
                    1,
                    &vr(Vr::AirshipAx),
                    1,
                    &1.0,
                    NR,
                )
            },
        ),
        (
            Stage::Instantiated,
            "fmi2SetDebugLogging",
            "categories[]",
            |f| unsafe { fmi2SetDebugLogging(f.c, FMI2_TRUE, 2, std::ptr::null()) },
        ),
        (
            Stage::Instantiated,
            "fmi2SetDebugLogging",
            "category name",
            |f| unsafe {
                fmi2SetDebugLogging(
                    f.c,
                    FMI2_TRUE,
                    2,
                    [c"logEvents".as_ptr(), std::ptr::null()].as_ptr(),
                )
            },
        ),
        (
            Stage::StepComplete,
            "fmi2GetFMUstate",
            "FMUstate",
            |f| unsafe { fmi2GetFMUstate(f.c, std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2SetFMUstate",
            "FMUstate",
            |f| unsafe { fmi2SetFMUstate(f.c, std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2FreeFMUstate",
            "FMUstate",
            |f| unsafe { fmi2FreeFMUstate(f.c, std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2SerializedFMUstateSize",
            "FMUstate",
            |f| unsafe { fmi2SerializedFMUstateSize(f.c, std::ptr::null_mut(), &mut 0) },
        ),
        (
            Stage::StepComplete,
            "fmi2SerializedFMUstateSize",
            "size",
            |f| unsafe { fmi2SerializedFMUstateSize(f.c, some_state(f), std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2SerializeFMUstate",
            "serializedState[]",
            |f| {
                let state = some_state(f);
                let size = f.serialize(state).len();
                // SAFETY: a live state; the FMU must check the null buffer.
                unsafe { fmi2SerializeFMUstate(f.c, state, std::ptr::null_mut(), size) }
            },
        ),
        (
            Stage::StepComplete,
            "fmi2DeSerializeFMUstate",
            "serializedState[]",
            |f| unsafe {
                fmi2DeSerializeFMUstate(f.c, std::ptr::null(), 100, &mut std::ptr::null_mut())
            },
        ),
        (
            Stage::StepComplete,
            "fmi2DeSerializeFMUstate",
            "FMUstate",
            |f| {
                let bytes = f.serialize(some_state(f));
                // SAFETY: valid bytes; the FMU must check the null slot.
                unsafe {
                    fmi2DeSerializeFMUstate(
                        f.c,
                        bytes.as_ptr() as *const fmi2Byte,
                        bytes.len(),
                        std::ptr::null_mut(),
                    )
                }
            },
        ),
        (Stage::StepComplete, "fmi2GetStatus", "value", |f| unsafe {
            fmi2GetStatus(f.c, 0, std::ptr::null_mut())
        }),
        (
            Stage::StepComplete,
            "fmi2GetRealStatus",
            "value",
            |f| unsafe { fmi2GetRealStatus(f.c, 2, std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetIntegerStatus",
            "value",
            |f| unsafe { fmi2GetIntegerStatus(f.c, 0, std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetBooleanStatus",
            "value",
            |f| unsafe { fmi2GetBooleanStatus(f.c, 3, std::ptr::null_mut()) },
        ),
        (
            Stage::StepComplete,
            "fmi2GetStringStatus",
            "value",
            |f| unsafe { fmi2GetStringStatus(f.c, 0, std::ptr::null_mut()) },
        ),
    ];
    for &(stage, function, argument, call) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, stage);
        let before = log.len();
        let s = call(&fmu);
        refused(&fmu, before, s, function, &[argument, "null"]);
    }
}

#[test]
fn impossibly_large_counts_are_refused() {
    let x = [0.0f64; 4];
    let mut y = [0.0f64; 4];
    let yp = y.as_mut_ptr();
    let v = [0u32; 4];
    let i = [0i32; 4];
    for n in [usize::MAX, usize::MAX / 2 + 1] {
        // (function, call): the FMU must refuse the count before touching the 4-element arrays.
        let cases: [(&str, DynCall); 5] = [
            // SAFETY (all): the count is a lie the FMU must catch before reading.
            ("fmi2GetReal", &|f| unsafe {
                fmi2GetReal(f.c, v.as_ptr(), n, yp)
            }),
            ("fmi2SetReal", &|f| unsafe {
                fmi2SetReal(f.c, v.as_ptr(), n, x.as_ptr())
            }),
            ("fmi2SetInteger", &|f| unsafe {
                fmi2SetInteger(f.c, v.as_ptr(), n, i.as_ptr())
            }),
            ("fmi2SetBoolean", &|f| unsafe {
                fmi2SetBoolean(f.c, v.as_ptr(), n, i.as_ptr())
            }),
            ("fmi2GetDirectionalDerivative", &|f| unsafe {
                fmi2GetDirectionalDerivative(f.c, v.as_ptr(), 1, v.as_ptr(), n, x.as_ptr(), yp)
            }),
        ];
        for (function, call) in cases {
            let log = Log::default();
            let fmu = at_stage(&log, Stage::StepComplete);
            let before = log.len();
            let s = call(&fmu);
            refused(&fmu, before, s, function, &["impossibly large"]);
        }
    }
    assert_eq!(y, [0.0; 4], "nothing written");
}

// ---------------------------------------------------------------------------------------------
// A. Value references and types
// ---------------------------------------------------------------------------------------------

/// Number of variables: the first value reference past the table.
fn past_the_table() -> u32 {
    tether::variables::VARIABLES.len() as u32
}

#[test]
fn unknown_value_references() {
    for bad in [9999, u32::MAX, past_the_table()] {
        let text = bad.to_string();
        // (stage, function, call with the bad value reference)
        let cases: [(Stage, &str, DynCall); 8] = [
            (Stage::StepComplete, "fmi2GetReal", &|f| {
                f.get_real_raw(&[vr(Vr::TopFz), bad]).0
            }),
            (Stage::StepComplete, "fmi2GetInteger", &|f| {
                f.get_integer_raw(bad).0
            }),
            (Stage::StepComplete, "fmi2GetBoolean", &|f| {
                f.get_boolean_raw(bad).0
            }),
            (Stage::StepComplete, "fmi2GetString", &|f| {
                let mut s: fmi2String = std::ptr::null();
                // SAFETY: one value reference, one writable output.
                unsafe { fmi2GetString(f.c, &bad, 1, &mut s) }
            }),
            (Stage::Initialization, "fmi2SetReal", &|f| {
                f.set_real_raw(&[vr(Vr::WindVx), bad], &[1.0, 1.0])
            }),
            (Stage::Instantiated, "fmi2SetInteger", &|f| {
                f.set_integer_raw(&[bad], &[1])
            }),
            (Stage::Initialization, "fmi2SetBoolean", &|f| {
                f.set_boolean_raw(&[bad], &[FMI2_TRUE])
            }),
            (Stage::StepComplete, "fmi2SetString", &|f| {
                // SAFETY: one value reference, one string.
                unsafe { fmi2SetString(f.c, &bad, 1, &c"x".as_ptr()) }
            }),
        ];
        for (stage, function, call) in cases {
            let log = Log::default();
            let fmu = at_stage(&log, stage);
            let before = log.len();
            let s = call(&fmu);
            let e = check_refusal(&fmu, before, s, function, &[&text]);
            if stage == Stage::Initialization && function == "fmi2SetReal" {
                // The good value before the bad one took no effect.
                assert_eq!(fmu.real(Vr::WindVx), 0.0, "{}", e.message);
            }
            assert_error_state_then_reset(&fmu);
        }
    }
}

#[test]
fn wrong_types() {
    // (stage, function, call, parts of the message)
    let cases: &[(Stage, &str, Call, &[&str])] = &[
        (
            Stage::StepComplete,
            "fmi2GetInteger",
            |f| f.get_integer_raw(vr(Vr::TopFz)).0,
            &["top.fz", "Real", "not Integer"],
        ),
        (
            Stage::StepComplete,
            "fmi2GetBoolean",
            |f| f.get_boolean_raw(vr(Vr::TetherSegments)).0,
            &["tether.segments", "Integer", "not Boolean"],
        ),
        (
            Stage::StepComplete,
            "fmi2GetReal",
            |f| f.get_real_raw(&[vr(Vr::ModelPlanar)]).0,
            &["model.planar", "Boolean", "not Real"],
        ),
        (
            Stage::StepComplete,
            "fmi2GetReal",
            |f| f.get_real_raw(&[vr(Vr::EnvAtmosphere)]).0,
            &["env.atmosphere", "Integer", "not Real"],
        ),
        (
            Stage::Initialization,
            "fmi2SetBoolean",
            |f| f.set_boolean_raw(&[vr(Vr::TetherSegments)], &[FMI2_TRUE]),
            &["tether.segments", "Integer", "not Boolean"],
        ),
        (
            Stage::Initialization,
            "fmi2SetBoolean",
            |f| f.set_boolean_raw(&[vr(Vr::WindVx)], &[FMI2_TRUE]),
            &["wind.vx", "Real", "not Boolean"],
        ),
        (
            Stage::Instantiated,
            "fmi2SetReal",
            |f| f.set_real_raw(&[vr(Vr::TetherSegments)], &[5.0]),
            &["tether.segments", "Integer", "not Real"],
        ),
        (
            Stage::Instantiated,
            "fmi2SetInteger",
            |f| f.set_integer_raw(&[vr(Vr::ModelPlanar)], &[1]),
            &["model.planar", "Boolean", "not Integer"],
        ),
        (
            Stage::Initialization,
            "fmi2SetInteger",
            |f| f.set_integer_raw(&[vr(Vr::AirshipZ)], &[100]),
            &["airship.z", "Real", "not Integer"],
        ),
        (
            Stage::StepComplete,
            "fmi2GetString",
            |f| {
                let mut s: fmi2String = std::ptr::null();
                // SAFETY: one value reference, one writable output.
                unsafe { fmi2GetString(f.c, &vr(Vr::BodyX), 1, &mut s) }
            },
            &["String"],
        ),
        (
            Stage::Initialization,
            "fmi2SetString",
            |f| {
                // SAFETY: one value reference, one string.
                unsafe { fmi2SetString(f.c, &vr(Vr::BodyMass), 1, &c"18".as_ptr()) }
            },
            &["String"],
        ),
    ];
    for &(stage, function, call, parts) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, stage);
        let before = log.len();
        let s = call(&fmu);
        refused(&fmu, before, s, function, parts);
    }
}

#[test]
fn fixed_parameters_after_initialization() {
    // (function, call, variable, read-back)
    type Read = fn(&Fmu) -> f64;
    let cases: &[(&str, Call, &str, Read)] = &[
        (
            "fmi2SetInteger",
            |f| f.set_integer(&[(Vr::TetherSegments, 30)]),
            "tether.segments",
            |f| f.integer(Vr::TetherSegments) as f64,
        ),
        (
            "fmi2SetReal",
            |f| f.set_real(&[(Vr::BodyMass, 30.0)]),
            "body.mass",
            |f| f.real(Vr::BodyMass),
        ),
        (
            "fmi2SetReal",
            |f| f.set_real(&[(Vr::TetherLength, 100.0)]),
            "tether.length",
            |f| f.real(Vr::TetherLength),
        ),
        (
            "fmi2SetReal",
            |f| f.set_real(&[(Vr::SolverTolerance, 1e-4)]),
            "solver.tolerance",
            |f| f.real(Vr::SolverTolerance),
        ),
        (
            "fmi2SetReal",
            |f| f.set_real(&[(Vr::EnvGravity, 1.6)]),
            "env.gravity",
            |f| f.real(Vr::EnvGravity),
        ),
        (
            "fmi2SetInteger",
            |f| f.set_integer(&[(Vr::EnvAtmosphere, 1)]),
            "env.atmosphere",
            |f| f.integer(Vr::EnvAtmosphere) as f64,
        ),
        (
            "fmi2SetInteger",
            |f| f.set_integer(&[(Vr::InitMode, 2)]),
            "init.mode",
            |f| f.integer(Vr::InitMode) as f64,
        ),
        (
            "fmi2SetBoolean",
            |f| f.set_boolean_raw(&[vr(Vr::ModelPlanar)], &[FMI2_TRUE]),
            "model.planar",
            |f| f.get_boolean_raw(vr(Vr::ModelPlanar)).1 as f64,
        ),
    ];
    for &(function, call, name, read) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        assert_eq!(fmu.step(0.0, 0.1), FMI2_OK);
        let value = read(&fmu);
        let outputs = fmu.reals(&OUTPUTS);
        let before = log.len();
        let s = call(&fmu);
        check_refusal(&fmu, before, s, function, &[name, "fixed"]);
        assert_eq!(read(&fmu), value, "{name} kept");
        assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&outputs), "{name}");
        assert_error_state_then_reset(&fmu);
    }
}

#[test]
fn computed_variables_cannot_be_set() {
    for stage in [Stage::Initialization, Stage::StepComplete] {
        let cases: &[(&str, Call, &str)] = &[
            ("fmi2SetReal", |f| f.set_real(&[(Vr::TopFz, 1.0)]), "top.fz"),
            (
                "fmi2SetInteger",
                |f| f.set_integer(&[(Vr::SolverEvaluations, 1)]),
                "solver.evaluations",
            ),
            (
                "fmi2SetReal",
                |f| f.set_real(&[(Vr::SolverLengthError, 0.0)]),
                "solver.length_error",
            ),
        ];
        for &(function, call, name) in cases {
            let log = Log::default();
            let fmu = at_stage(&log, stage);
            let before = log.len();
            let s = call(&fmu);
            refused(&fmu, before, s, function, &[name, "computed by the FMU"]);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// A. Non-finite and absurd values
// ---------------------------------------------------------------------------------------------

/// The outputs of the interface, in a fixed order.
const OUTPUTS: [Vr; 12] = [
    Vr::BodyX,
    Vr::BodyY,
    Vr::BodyZ,
    Vr::BodyVx,
    Vr::BodyVy,
    Vr::BodyVz,
    Vr::TopFx,
    Vr::TopFy,
    Vr::TopFz,
    Vr::TopTension,
    Vr::TetherLength,
    Vr::TetherMinTension,
];

/// Bit patterns, for exact comparisons.
fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|x| x.to_bits()).collect()
}

const NON_FINITE: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

#[test]
fn non_finite_inputs_are_refused_and_the_last_good_value_kept() {
    let inputs = [
        (Vr::AirshipX, "airship.x"),
        (Vr::AirshipVz, "airship.vz"),
        (Vr::AirshipAz, "airship.az"),
        (Vr::WindVy, "wind.vy"),
        (Vr::WinchRate, "winch.rate"),
    ];
    for bad in NON_FINITE {
        for (v, name) in inputs {
            for stage in [Stage::Initialization, Stage::StepComplete] {
                let log = Log::default();
                let fmu = at_stage(&log, stage);
                assert_eq!(fmu.set_real(&[(v, 0.25)]), FMI2_OK);
                if stage == Stage::StepComplete {
                    assert_eq!(fmu.step(0.0, 0.05), FMI2_OK, "log:\n{}", log.dump());
                }
                let kept = fmu.real(v);
                let outputs = fmu.reals(&OUTPUTS);
                let before = log.len();
                let s = fmu.set_real(&[(Vr::WindVx, 1.5), (v, bad)]);
                let e = check_refusal(&fmu, before, s, "fmi2SetReal", &[name]);
                assert!(
                    e.message
                        .to_lowercase()
                        .contains(&bad.to_string().to_lowercase()),
                    "the message should name the value {bad}: {}",
                    e.message
                );
                assert_eq!(fmu.real(v).to_bits(), kept.to_bits(), "{name} kept");
                assert_eq!(fmu.real(Vr::WindVx), 0.0, "nothing of the call applied");
                assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&outputs));
                assert_error_state_then_reset(&fmu);
            }
        }
    }
}

/// Checks that setting one Real parameter to `x` in `stage` is refused with a message naming
/// the variable, the value (`shown`) and the range, and that the old value is kept.
#[track_caller]
fn real_parameter_refused(stage: Stage, v: Vr, x: f64, name: &str, shown: &[&str]) {
    let log = Log::default();
    let fmu = at_stage(&log, stage);
    let kept = fmu.real(v);
    let before = log.len();
    let s = fmu.set_real(&[(v, x)]);
    let mut parts = vec![name, "range"];
    parts.extend_from_slice(shown);
    check_refusal(&fmu, before, s, "fmi2SetReal", &parts);
    assert_eq!(fmu.real(v).to_bits(), kept.to_bits(), "{name} kept");
    assert_error_state_then_reset(&fmu);
}

#[test]
fn non_finite_parameters_are_refused() {
    for bad in NON_FINITE {
        let shown = bad.to_string();
        for (v, name) in [
            (Vr::BodyMass, "body.mass"),
            (Vr::TetherLength, "tether.length"),
            (Vr::SolverTolerance, "solver.tolerance"),
            (Vr::EnvAirDensity, "env.air_density"),
            (Vr::TetherLinearDensity, "tether.linear_density"),
        ] {
            real_parameter_refused(Stage::Initialization, v, bad, name, &[&shown]);
        }
        // Tunable ones after initialization, too.
        for (v, name) in [
            (Vr::TetherCdNormal, "tether.cd_normal"),
            (Vr::BodyCdArea, "body.cd_area"),
        ] {
            real_parameter_refused(Stage::StepComplete, v, bad, name, &[&shown]);
        }
    }
}

#[test]
fn absurd_real_parameters_are_refused() {
    let cases: &[(Vr, f64, &str, &[&str])] = &[
        (Vr::BodyMass, -1.0, "body.mass", &["-1", "[0, 1e7]"]),
        (Vr::BodyMass, -1e300, "body.mass", &["-1e300"]),
        (Vr::BodyMass, 1e300, "body.mass", &["1e300"]),
        (Vr::TetherLength, 0.0, "tether.length", &["= 0 ", "1e-3"]),
        (Vr::TetherLength, 1e7, "tether.length", &["1e7", "1e6"]),
        (
            Vr::SolverTolerance,
            1e-20,
            "solver.tolerance",
            &["1e-20", "1e-12"],
        ),
        (
            Vr::SolverTolerance,
            0.0,
            "solver.tolerance",
            &["1e-12", "1e-2"],
        ),
        (Vr::SolverTolerance, -1e-6, "solver.tolerance", &["-1e-6"]),
        (Vr::EnvGravity, -9.81, "env.gravity", &["-9.81"]),
        (
            Vr::TetherLinearDensity,
            -0.1,
            "tether.linear_density",
            &["-0.1"],
        ),
        (Vr::TetherDiameter, 11.0, "tether.diameter", &["11", "10"]),
        (Vr::EnvAirDensity, -1.0, "env.air_density", &["-1"]),
        (Vr::WinchMaxLength, 0.0, "winch.max_length", &["1e-3"]),
    ];
    for &(v, x, name, shown) in cases {
        real_parameter_refused(Stage::Initialization, v, x, name, shown);
    }
    real_parameter_refused(
        Stage::StepComplete,
        Vr::TetherCdNormal,
        -0.5,
        "tether.cd_normal",
        &["-0.5", "[0, 100]"],
    );
}

#[test]
fn absurd_segment_counts_are_refused() {
    for (x, shown) in [
        (0, "0"),
        (-1, "-1"),
        (1_000_000, "1e6"),
        (100_001, "1.00001e5"),
        (i32::MAX, "2.147483647e9"),
        (i32::MIN, "-2.147483648e9"),
    ] {
        for stage in [Stage::Instantiated, Stage::Initialization] {
            let log = Log::default();
            let fmu = at_stage(&log, stage);
            let before = log.len();
            let s = fmu.set_integer(&[(Vr::TetherSegments, x)]);
            check_refusal(
                &fmu,
                before,
                s,
                "fmi2SetInteger",
                &["tether.segments", shown, "range", "[1, 1e5]"],
            );
            assert_eq!(fmu.integer(Vr::TetherSegments), 10, "kept");
            assert_error_state_then_reset(&fmu);
        }
    }
    // solver.max_steps and the enumerations, too.
    for (v, x, name, shown) in [
        (Vr::SolverMaxSteps, 0, "solver.max_steps", "= 0 "),
        (
            Vr::SolverMaxSteps,
            i32::MAX,
            "solver.max_steps",
            "2.147483647e9",
        ),
        (Vr::EnvAtmosphere, 0, "env.atmosphere", "= 0 "),
        (Vr::EnvAtmosphere, i32::MIN, "env.atmosphere", "-2147483648"),
        (Vr::InitMode, 3, "init.mode", "= 3 "),
    ] {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::Initialization);
        let before = log.len();
        let s = fmu.set_integer(&[(v, x)]);
        refused(&fmu, before, s, "fmi2SetInteger", &[name, shown, "range"]);
    }
}

#[test]
fn the_largest_valid_segment_count_is_accepted_without_building() {
    // 1e5 segments is the table's maximum: setting it is fine (nothing is built yet).
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Instantiated);
    assert_eq!(fmu.set_integer(&[(Vr::TetherSegments, 100_000)]), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.integer(Vr::TetherSegments), 100_000);
    assert_eq!(fmu.set_integer(&[(Vr::TetherSegments, 1)]), FMI2_OK);
    assert_eq!(fmu.exit_init(), FMI2_OK, "log:\n{}", log.dump());
    assert_eq!(fmu.step(0.0, 0.1), FMI2_OK, "log:\n{}", log.dump());
    log.sane();
}

#[test]
fn master_tolerance_is_only_a_hint() {
    // fmi2SetupExperiment's tolerance is not used (solver.tolerance governs): even 1e-20 is
    // accepted, and the run works.
    for tol in [1e-20, 0.0, -1.0, 1e300] {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::Instantiated);
        // SAFETY: live instance.
        let s = unsafe { fmi2SetupExperiment(fmu.c, FMI2_TRUE, tol, 0.0, FMI2_FALSE, 0.0) };
        assert_eq!(s, FMI2_OK, "tolerance {tol}; log:\n{}", log.dump());
        assert_eq!(fmu.enter_init(), FMI2_OK);
        assert_eq!(fmu.exit_init(), FMI2_OK);
        assert_eq!(fmu.step(0.0, 0.1), FMI2_OK, "log:\n{}", log.dump());
        log.sane();
    }
}

#[test]
fn bad_experiment_setups_are_refused() {
    let cases: &[(f64, bool, f64, &[&str])] = &[
        (f64::NAN, false, 0.0, &["startTime", "NaN"]),
        (f64::INFINITY, false, 0.0, &["startTime", "inf"]),
        (f64::NEG_INFINITY, true, 1.0, &["startTime"]),
        (1.0, true, 0.5, &["stopTime", "0.5"]),
        (0.0, true, f64::NAN, &["stopTime", "NaN"]),
        (0.0, true, f64::NEG_INFINITY, &["stopTime"]),
    ];
    for &(start, stop_defined, stop, parts) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::Instantiated);
        let before = log.len();
        // SAFETY: live instance.
        let s = unsafe {
            fmi2SetupExperiment(fmu.c, FMI2_FALSE, 0.0, start, stop_defined as i32, stop)
        };
        refused(&fmu, before, s, "fmi2SetupExperiment", parts);
    }
}

#[test]
fn bad_steps_are_refused() {
    // (current time, step size, parts of the message)
    let cases: &[(f64, f64, &[&str])] = &[
        (0.0, 0.0, &["communicationStepSize", "0"]),
        (0.0, -1.0, &["communicationStepSize", "-1"]),
        (0.0, f64::NAN, &["communicationStepSize", "NaN"]),
        (0.0, f64::INFINITY, &["communicationStepSize", "inf"]),
        (0.0, f64::NEG_INFINITY, &["communicationStepSize"]),
        (1.0, 0.1, &["currentCommunicationPoint", "1"]),
        (-0.1, 0.1, &["currentCommunicationPoint"]),
        (f64::NAN, 0.1, &["currentCommunicationPoint", "NaN"]),
        (f64::INFINITY, 0.1, &["currentCommunicationPoint", "inf"]),
    ];
    for &(t, h, parts) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let outputs = fmu.reals(&OUTPUTS);
        let before = log.len();
        let s = fmu.step(t, h);
        check_refusal(&fmu, before, s, "fmi2DoStep", parts);
        assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&outputs), "t {t} h {h}");
        assert_error_state_then_reset(&fmu);
    }
    // Past the stop time.
    let log = Log::default();
    let fmu = Fmu::new(&log, "hostile");
    assert_eq!(fmu.set_integer(&[(Vr::TetherSegments, 5)]), FMI2_OK);
    // SAFETY: live instance.
    let s = unsafe { fmi2SetupExperiment(fmu.c, FMI2_FALSE, 0.0, 0.0, FMI2_TRUE, 0.15) };
    assert_eq!(s, FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.exit_init(), FMI2_OK);
    assert_eq!(fmu.step(0.0, 0.1), FMI2_OK);
    let before = log.len();
    let s = fmu.step(0.1, 0.1);
    refused(&fmu, before, s, "fmi2DoStep", &["stopTime", "0.15"]);
}

#[test]
fn tiny_steps_do_not_break_the_instance() {
    for h in [1e-300, f64::MIN_POSITIVE, 1e-15, 1e-9] {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let s = fmu.step(0.0, h);
        assert!(
            s == FMI2_OK || s == FMI2_WARNING,
            "h = {h}: status {s}; log:\n{}",
            log.dump()
        );
        let out = fmu.reals(&OUTPUTS);
        assert!(out.iter().all(|x| x.is_finite()), "h = {h}: {out:?}");
        assert_eq!(fmu.step(h, 0.1), FMI2_OK, "h = {h}; log:\n{}", log.dump());
        log.sane();
    }
}

#[test]
fn bad_derivative_requests_are_refused() {
    // (function, call, parts of the message)
    // SAFETY (all closures): one-element arrays, live instance.
    let cases: &[(&str, Call, &[&str])] = &[
        (
            "fmi2SetRealInputDerivatives",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &vr(Vr::AirshipAx), 1, &0, &1.0) },
            &["order 0", "airship.ax"],
        ),
        (
            "fmi2SetRealInputDerivatives",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &vr(Vr::AirshipAx), 1, &i32::MIN, &1.0) },
            &["airship.ax", ">= 1"],
        ),
        (
            "fmi2SetRealInputDerivatives",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &vr(Vr::WindVx), 1, &1, &f64::NAN) },
            &["wind.vx", "NaN"],
        ),
        (
            "fmi2SetRealInputDerivatives",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &vr(Vr::TopFz), 1, &1, &1.0) },
            &["top.fz", "not an input"],
        ),
        (
            "fmi2SetRealInputDerivatives",
            |f| unsafe { fmi2SetRealInputDerivatives(f.c, &9999, 1, &1, &1.0) },
            &["9999"],
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |f| unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(Vr::TopFz), 1, &2, &mut 0.0) },
            &["order 2", "top.fz"],
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |f| unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(Vr::TopFz), 1, &0, &mut 0.0) },
            &["order 0"],
        ),
        (
            "fmi2GetRealOutputDerivatives",
            |f| unsafe { fmi2GetRealOutputDerivatives(f.c, &vr(Vr::AirshipX), 1, &1, &mut 0.0) },
            &["airship.x", "not an output"],
        ),
        (
            "fmi2GetDirectionalDerivative",
            |f| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    &vr(Vr::TopFz),
                    1,
                    &vr(Vr::TopFx),
                    1,
                    &1.0,
                    &mut 0.0,
                )
            },
            &["top.fx", "not an input"],
        ),
        (
            "fmi2GetDirectionalDerivative",
            |f| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    &vr(Vr::WindVx),
                    1,
                    &vr(Vr::AirshipAx),
                    1,
                    &1.0,
                    &mut 0.0,
                )
            },
            &["wind.vx", "not an output"],
        ),
        (
            "fmi2GetDirectionalDerivative",
            |f| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    &vr(Vr::TopFz),
                    1,
                    &vr(Vr::AirshipAx),
                    1,
                    &f64::INFINITY,
                    &mut 0.0,
                )
            },
            &["dvKnown", "inf"],
        ),
        (
            "fmi2GetDirectionalDerivative",
            |f| unsafe {
                fmi2GetDirectionalDerivative(
                    f.c,
                    &u32::MAX,
                    1,
                    &vr(Vr::AirshipAx),
                    1,
                    &1.0,
                    &mut 0.0,
                )
            },
            &["4294967295"],
        ),
    ];
    for &(function, call, parts) in cases {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let before = log.len();
        let s = call(&fmu);
        refused(&fmu, before, s, function, parts);
    }
}

#[test]
fn bad_log_categories_are_refused_and_escaped() {
    for (category, shown) in [
        (c"logNonsense", "logNonsense"),
        (c"", "\"\""),
        (c"%s%n%d%%", "%s%n%d%%"),
    ] {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let before = log.len();
        let cats = [c"logEvents".as_ptr(), category.as_ptr()];
        // SAFETY: two valid category strings.
        let s = unsafe { fmi2SetDebugLogging(fmu.c, FMI2_TRUE, 2, cats.as_ptr()) };
        // check_refusal also checks that the message is a safe printf format.
        let e = check_refusal(&fmu, before, s, "fmi2SetDebugLogging", &[shown]);
        if shown.contains('%') {
            assert!(e.raw.contains("%%s%%n%%d%%%%"), "{:?}", e.raw);
        }
        // All or nothing: logEvents before the bad name was not switched on.
        let before = log.len();
        assert_eq!(fmu.get_real_raw(&[vr(Vr::TopFz)]).0, FMI2_OK);
        assert_eq!(fmu.reset(), FMI2_OK);
        assert!(
            log.since(before).is_empty(),
            "no events were switched on; log:\n{}",
            log.dump()
        );
        drop(fmu);
    }
}

#[test]
fn unavailable_status_kinds_are_discarded_without_harm() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    // SAFETY (all closures): live instance, writable outputs.
    let cases: &[(&str, Call)] = &[
        ("fmi2GetStatus", |f| unsafe {
            fmi2GetStatus(f.c, 0, &mut 0)
        }),
        ("fmi2GetRealStatus", |f| unsafe {
            fmi2GetRealStatus(f.c, 0, &mut 0.0)
        }),
        ("fmi2GetRealStatus", |f| unsafe {
            fmi2GetRealStatus(f.c, -1, &mut 0.0)
        }),
        ("fmi2GetIntegerStatus", |f| unsafe {
            fmi2GetIntegerStatus(f.c, 1, &mut 0)
        }),
        ("fmi2GetBooleanStatus", |f| unsafe {
            fmi2GetBooleanStatus(f.c, 2, &mut 0)
        }),
        ("fmi2GetBooleanStatus", |f| unsafe {
            fmi2GetBooleanStatus(f.c, i32::MAX, &mut 0)
        }),
        ("fmi2GetStringStatus", |f| unsafe {
            fmi2GetStringStatus(f.c, 0, &mut std::ptr::null())
        }),
    ];
    let mut t = 0.0;
    for &(function, call) in cases {
        let before = log.len();
        assert_eq!(call(&fmu), FMI2_DISCARD, "{function}");
        let e = log.expect(before, FMI2_DISCARD, &[function, "not available"]);
        assert_eq!(e.category, "logStatusDiscard");
        // fmi2Discard of a status query is harmless: the instance still steps.
        assert_eq!(
            fmu.step(t, 0.05),
            FMI2_OK,
            "after {function}; log:\n{}",
            log.dump()
        );
        t += 0.05;
    }
    log.sane();
}

// ---------------------------------------------------------------------------------------------
// A. Instantiation: GUID, resource locations, strings, logger
// ---------------------------------------------------------------------------------------------

#[test]
fn wrong_guids_are_refused() {
    let good = guid();
    let mut upper = good.to_uppercase();
    if upper == good {
        upper = good.to_lowercase();
    }
    let mut wrong: Vec<Vec<u8>> = vec![
        b"{00000000-0000-0000-0000-000000000000}".to_vec(),
        Vec::new(),
        format!("{good} ").into_bytes(),
        format!(" {good}").into_bytes(),
        good.as_bytes()[..good.len() - 1].to_vec(),
        good.trim_matches(|c| c == '{' || c == '}')
            .as_bytes()
            .to_vec(),
        upper.into_bytes(),
        "x".repeat(100_000).into_bytes(),
        vec![0xff, 0xfe, b'{', 0x80],
    ];
    wrong.push(format!("{good}%s%n").into_bytes());
    for bytes in wrong {
        let log = Log::default();
        let cb = log.callbacks();
        let g = CString::new(bytes.clone()).expect("no NUL");
        let c = instantiate(c"hostile", &g, c"file:///tmp", &cb, false);
        assert!(
            c.is_null(),
            "GUID {:?} accepted",
            String::from_utf8_lossy(&bytes)
        );
        let e = log.expect(0, FMI2_ERROR, &["fmi2Instantiate", "GUID", &good]);
        assert_eq!(e.instance, "hostile");
        assert_eq!(e.category, "logStatusError");
        log.sane();
    }
}

/// Runs a short life cycle on a fresh instance, asserting every call succeeds.
#[track_caller]
fn short_run(c: fmi2Component, what: &str) {
    let seg = vr(Vr::TetherSegments);
    // SAFETY: `c` is a live instance; one-element arrays.
    unsafe {
        assert_eq!(fmi2SetInteger(c, &seg, 1, &4), FMI2_OK, "{what}");
        assert_eq!(
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
            FMI2_OK,
            "{what}"
        );
        assert_eq!(fmi2EnterInitializationMode(c), FMI2_OK, "{what}");
        assert_eq!(fmi2ExitInitializationMode(c), FMI2_OK, "{what}");
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, FMI2_TRUE), FMI2_OK, "{what}");
        let mut x = f64::NAN;
        assert_eq!(fmi2GetReal(c, &vr(Vr::TopTension), 1, &mut x), FMI2_OK);
        assert!(x > 0.0, "{what}: top.tension {x}");
        assert_eq!(fmi2Terminate(c), FMI2_OK, "{what}");
    }
}

#[test]
fn odd_resource_locations_are_accepted() {
    let long = format!("file:///{}", "a/".repeat(20_000));
    let locations: Vec<Vec<u8>> = vec![
        b"file:///tmp/a%20b/c%25d/resources".to_vec(),
        b"file:///tmp/a b/".to_vec(),
        b"file:///tmp/%zz%/%".to_vec(),
        b"file:///C:/Program Files/x%/".to_vec(),
        b"".to_vec(),
        b"not a uri at all".to_vec(),
        vec![b'f', b'i', b'l', b'e', b':', 0xff, 0xc3, 0x28],
        long.into_bytes(),
    ];
    for bytes in locations {
        let what = String::from_utf8_lossy(&bytes[..bytes.len().min(60)]).into_owned();
        let log = Log::default();
        let cb = log.callbacks();
        let r = CString::new(bytes).expect("no NUL");
        let c = instantiate(c"hostile", &guid_c(), &r, &cb, true);
        assert!(!c.is_null(), "{what}: refused; log:\n{}", log.dump());
        short_run(c, &what);
        // SAFETY: live instance, freed once.
        unsafe { fmi2FreeInstance(c) };
        assert!(
            log.entries().iter().all(|e| e.status == FMI2_OK),
            "{what}; log:\n{}",
            log.dump()
        );
        log.sane();
    }
    // A null resource location (allowed when the FMU needs no resources).
    let log = Log::default();
    let cb = log.callbacks();
    let g = guid_c();
    // SAFETY: valid pointers except the null resource location.
    let c = unsafe {
        fmi2Instantiate(
            c"hostile".as_ptr(),
            FMI2_COSIMULATION,
            g.as_ptr(),
            std::ptr::null(),
            &cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    assert!(!c.is_null(), "log:\n{}", log.dump());
    short_run(c, "null resource location");
    // SAFETY: live instance, freed once.
    unsafe { fmi2FreeInstance(c) };
}

#[test]
fn callers_strings_are_copied() {
    let log = Log::default();
    let cb = Box::new(log.callbacks());
    let mut name = b"original-name\0".to_vec();
    let mut g = guid_c().into_bytes_with_nul();
    let mut resources = b"file:///tmp/a%20b/resources\0".to_vec();
    // SAFETY: NUL-terminated buffers, valid callbacks.
    let c = unsafe {
        fmi2Instantiate(
            name.as_ptr() as *const c_char,
            FMI2_COSIMULATION,
            g.as_ptr() as *const c_char,
            resources.as_ptr() as *const c_char,
            &*cb,
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    assert!(!c.is_null(), "log:\n{}", log.dump());
    // Overwrite and free the caller's buffers.
    for buffer in [&mut name, &mut g, &mut resources] {
        let n = buffer.len() - 1;
        buffer[..n].fill(b'X');
    }
    drop((name, g, resources));
    let junk: Vec<Vec<u8>> = (0..64).map(|_| vec![b'Y'; 40]).collect();
    short_run(c, "after overwriting the strings");
    // An error and an event both carry the original name.
    let v = 4242;
    let mut x = 0.0;
    // SAFETY: live instance, one-element arrays.
    assert_eq!(unsafe { fmi2GetReal(c, &v, 1, &mut x) }, FMI2_ERROR);
    let e = log.expect(0, FMI2_ERROR, &["fmi2GetReal", "4242"]);
    assert_eq!(e.instance, "original-name");
    // SAFETY: live instance; categories with count 0 means all.
    unsafe {
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(
            fmi2SetDebugLogging(c, FMI2_TRUE, 0, std::ptr::null()),
            FMI2_OK
        );
    }
    short_run(c, "after reset");
    let e = log.expect(0, FMI2_OK, &["initialized"]);
    assert_eq!(e.instance, "original-name");
    drop(junk);
    // SAFETY: live instance, freed once.
    unsafe { fmi2FreeInstance(c) };
    log.sane();
}

#[test]
fn odd_instance_names_are_kept_verbatim() {
    for name in [
        c"",
        c"%s%n%d",
        c"name with spaces and \xc3\xa9",
        c"\x01\x7f",
    ] {
        let log = Log::default();
        let cb = log.callbacks();
        let c = instantiate(name, &guid_c(), c"file:///tmp", &cb, false);
        assert!(!c.is_null(), "{name:?} refused; log:\n{}", log.dump());
        let mut x = 0.0;
        // SAFETY: live instance; an unknown value reference to provoke a log line.
        assert_eq!(unsafe { fmi2GetReal(c, &777, 1, &mut x) }, FMI2_ERROR);
        let e = log.expect(0, FMI2_ERROR, &["fmi2GetReal"]);
        assert_eq!(e.instance, name.to_string_lossy(), "{name:?}");
        // SAFETY: live instance.
        assert_eq!(unsafe { fmi2Reset(c) }, FMI2_OK);
        short_run(c, &name.to_string_lossy());
        // SAFETY: live instance, freed once.
        unsafe { fmi2FreeInstance(c) };
        log.sane();
    }
}

#[test]
fn a_null_logger_is_silent_but_statuses_stay_right() {
    let cb = Box::new(quiet_callbacks());
    // A wrong GUID with nowhere to log: still refused, no crash.
    let c = instantiate(c"quiet", c"{nope}", c"file:///tmp", &cb, true);
    assert!(c.is_null());
    let c = instantiate(c"quiet", &guid_c(), c"file:///tmp", &cb, true);
    assert!(!c.is_null());
    // SAFETY: live instance (with logging on: events go nowhere); one-element arrays.
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(c, FMI2_TRUE, 0, std::ptr::null()),
            FMI2_OK
        );
        let mut x = 0.0;
        assert_eq!(fmi2GetReal(c, &vr(Vr::TopFz), 1, &mut x), FMI2_ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, FMI2_TRUE), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(fmi2SetReal(c, &vr(Vr::BodyMass), 1, &f64::NAN), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        assert_eq!(fmi2GetStatus(c, 0, &mut 0), FMI2_ERROR);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        short_run(c, "null logger");
        assert_eq!(fmi2GetRealStatus(c, 0, &mut x), FMI2_DISCARD);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), FMI2_OK);
        let junk = [1u8; 64];
        let mut other: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(
            fmi2DeSerializeFMUstate(c, junk.as_ptr() as *const fmi2Byte, 64, &mut other),
            FMI2_ERROR
        );
        assert!(other.is_null());
        assert_eq!(fmi2SetFMUstate(c, state), FMI2_OK);
        assert_eq!(fmi2FreeFMUstate(c, &mut state), FMI2_OK);
        assert_eq!(fmi2Reset(c), FMI2_OK);
        fmi2FreeInstance(c);
    }
    // A logger with a null environment (our logger ignores it): also fine.
    let log = Log::default();
    let mut cb = log.callbacks();
    cb.componentEnvironment = std::ptr::null_mut();
    let c = instantiate(c"no env", &guid_c(), c"file:///tmp", &cb, true);
    assert!(!c.is_null());
    short_run(c, "null environment");
    // SAFETY: live instance, freed once.
    unsafe { fmi2FreeInstance(c) };
}

// ---------------------------------------------------------------------------------------------
// A. FMU state misuse
// ---------------------------------------------------------------------------------------------

const NOT_OURS: &str = "not made by this instance";

/// Every way of using `state` that the instance must refuse, each checked on a fresh
/// instance (the refusal moves it to Error) with a log line naming the function.
#[track_caller]
fn state_refused(make: impl Fn(&Fmu) -> fmi2FMUstate, what: &str) {
    // (function, use of the bad state)
    type Use = fn(&Fmu, fmi2FMUstate) -> fmi2Status;
    let uses: [(&str, Use); 4] = [
        ("fmi2SetFMUstate", |f, s| f.set_state(s)),
        ("fmi2FreeFMUstate", |f, s| {
            let mut slot = s;
            let r = f.free_state(&mut slot);
            assert_eq!(slot, s, "a refused free must leave the slot alone");
            r
        }),
        ("fmi2SerializedFMUstateSize", |f, s| {
            let mut size = 12345;
            // SAFETY: live instance, writable size; the FMU must check the state.
            let r = unsafe { fmi2SerializedFMUstateSize(f.c, s, &mut size) };
            assert_eq!(size, 12345, "nothing written for a refused state");
            r
        }),
        ("fmi2SerializeFMUstate", |f, s| {
            let mut buffer = [0u8; 64];
            // SAFETY: 64 writable bytes; the FMU must check the state.
            let r =
                unsafe { fmi2SerializeFMUstate(f.c, s, buffer.as_mut_ptr() as *mut fmi2Byte, 64) };
            assert_eq!(buffer, [0; 64], "nothing written for a refused state");
            r
        }),
    ];
    for (function, use_it) in uses {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let state = make(&fmu);
        let before = log.len();
        let s = use_it(&fmu, state);
        let e = check_refusal(&fmu, before, s, function, &["FMUstate"]);
        assert!(
            e.message.contains(NOT_OURS) || e.message.contains("null"),
            "{what}: {}",
            e.message
        );
        assert_error_state_then_reset(&fmu);
    }
}

#[test]
fn a_freed_state_is_refused() {
    state_refused(
        |f| {
            let mut state = some_state(f);
            let address = state;
            assert_eq!(f.free_state(&mut state), FMI2_OK);
            assert!(state.is_null(), "the slot is nulled");
            address
        },
        "freed",
    );
}

#[test]
fn a_state_of_another_instance_is_refused() {
    let other_log = Log::default();
    let other = at_stage(&other_log, Stage::StepComplete);
    let foreign = some_state(&other);
    state_refused(|_| foreign, "foreign");
    // It still works for its owner, and can be freed by it.
    assert_eq!(other.set_state(foreign), FMI2_OK);
    let mut slot = foreign;
    assert_eq!(other.free_state(&mut slot), FMI2_OK);
    other_log.sane();
}

#[test]
fn junk_state_pointers_are_refused() {
    let mut junk = Box::new([0x5au8; 256]);
    let address = junk.as_mut_ptr() as fmi2FMUstate;
    state_refused(|_| address, "heap junk");
    assert!(junk.iter().all(|&b| b == 0x5a), "junk untouched");
    state_refused(|_| 1usize as fmi2FMUstate, "misaligned");
    state_refused(|_| usize::MAX as fmi2FMUstate, "top of memory");
    state_refused(|f| f.c, "the instance itself");
}

#[test]
fn freeing_a_state_twice_is_refused() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    let mut state = some_state(&fmu);
    let mut copy = state;
    assert_eq!(fmu.free_state(&mut state), FMI2_OK);
    assert_eq!(
        fmu.free_state(&mut state),
        FMI2_OK,
        "a nulled slot is harmless"
    );
    let before = log.len();
    let s = fmu.free_state(&mut copy);
    refused(&fmu, before, s, "fmi2FreeFMUstate", &[NOT_OURS]);
}

#[test]
fn getting_into_a_slot_with_junk_makes_a_new_state() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    let mut junk = Box::new([0xa5u8; 128]);
    let junk_address = junk.as_mut_ptr() as fmi2FMUstate;
    let mut slot = junk_address;
    assert_eq!(fmu.get_state(&mut slot), FMI2_OK);
    assert_ne!(slot, junk_address, "a new state, not a write through junk");
    assert!(junk.iter().all(|&b| b == 0xa5));
    // Also when deserializing.
    let bytes = fmu.serialize(slot);
    let mut slot2 = junk_address;
    assert_eq!(fmu.deserialize(&bytes, &mut slot2), FMI2_OK);
    assert_ne!(slot2, junk_address);
    assert_ne!(slot2, slot);
    assert!(junk.iter().all(|&b| b == 0xa5));
    // A slot holding a freed state: also a new one.
    let mut freed = slot2;
    assert_eq!(fmu.free_state(&mut freed), FMI2_OK);
    let mut slot3 = slot2;
    assert_eq!(fmu.get_state(&mut slot3), FMI2_OK);
    assert!(!slot3.is_null());
    for s in [slot, slot3] {
        assert_eq!(fmu.set_state(s), FMI2_OK);
    }
    for mut s in [slot, slot3] {
        assert_eq!(fmu.free_state(&mut s), FMI2_OK);
    }
    log.sane();
}

#[test]
fn a_state_survives_reset_and_restores_the_state_machine() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    assert_eq!(fmu.step(0.0, 0.1), FMI2_OK);
    let mut state = some_state(&fmu);
    let outputs = fmu.reals(&OUTPUTS);
    assert_eq!(fmu.reset(), FMI2_OK);
    assert_eq!(fmu.set_state(state), FMI2_OK, "log:\n{}", log.dump());
    assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&outputs));
    // Back in StepComplete at t = 0.1: stepping on works, a wrong time does not.
    assert_eq!(fmu.step(0.1, 0.1), FMI2_OK, "log:\n{}", log.dump());
    // An Instantiated-state snapshot takes it back to Instantiated.
    assert_eq!(fmu.reset(), FMI2_OK);
    let mut early = some_state(&fmu);
    assert_eq!(fmu.set_state(state), FMI2_OK);
    assert_eq!(fmu.set_state(early), FMI2_OK);
    let before = log.len();
    let s = fmu.step(0.1, 0.1);
    check_refusal(
        &fmu,
        before,
        s,
        "fmi2DoStep",
        &["illegal call sequence", "Instantiated"],
    );
    assert_eq!(fmu.free_state(&mut state), FMI2_OK);
    assert_eq!(fmu.free_state(&mut early), FMI2_OK);
}

// ---------------------------------------------------------------------------------------------
// A. Serialized FMU states
// ---------------------------------------------------------------------------------------------

/// A small deterministic generator (xorshift64*), for reproducible junk.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }
}

/// A stepped instance with a valid serialized state of it.
fn stepped_with_bytes(log: &Log) -> (Fmu<'_>, Vec<u8>) {
    let fmu = at_stage(log, Stage::StepComplete);
    assert_eq!(fmu.set_real(&[(Vr::WindVx, 3.0)]), FMI2_OK);
    assert_eq!(fmu.step(0.0, 0.1), FMI2_OK);
    let state = some_state(&fmu);
    let bytes = fmu.serialize(state);
    (fmu, bytes)
}

/// Feeds every candidate to fmi2DeSerializeFMUstate on one instance (allowed in the Error
/// state, so one instance takes them all): each must be refused with a log line, the slot
/// left null; then the Error state and recovery are checked.
#[track_caller]
fn all_refused(fmu: &Fmu, candidates: &[(String, Vec<u8>)]) {
    for (what, bytes) in candidates {
        let before = fmu.log.len();
        let mut slot: fmi2FMUstate = std::ptr::null_mut();
        let s = fmu.deserialize(bytes, &mut slot);
        assert_eq!(s, FMI2_ERROR, "{what} was accepted");
        assert!(slot.is_null(), "{what}: no state made");
        let lines = fmu.log.since(before);
        assert!(
            lines.len() == 1
                && lines[0].status == FMI2_ERROR
                && lines[0]
                    .message
                    .starts_with("fmi2DeSerializeFMUstate: refused: "),
            "{what}: {lines:?}"
        );
    }
    fmu.log.sane();
    assert_error_state_then_reset(fmu);
}

#[test]
fn truncated_serialized_states_are_refused() {
    let log = Log::default();
    let (fmu, bytes) = stepped_with_bytes(&log);
    let candidates: Vec<_> = (1..bytes.len())
        .map(|n| {
            (
                format!("first {n} of {} bytes", bytes.len()),
                bytes[..n].to_vec(),
            )
        })
        .chain((1..bytes.len()).step_by(7).map(|n| {
            (
                format!("last {} of {} bytes", bytes.len() - n, bytes.len()),
                bytes[n..].to_vec(),
            )
        }))
        .collect();
    all_refused(&fmu, &candidates);
}

#[test]
fn bit_flipped_serialized_states_are_refused() {
    let log = Log::default();
    let (fmu, bytes) = stepped_with_bytes(&log);
    let mut candidates = Vec::new();
    for i in 0..bytes.len() {
        for bit in 0..8 {
            let mut bad = bytes.clone();
            bad[i] ^= 1 << bit;
            candidates.push((format!("bit {bit} of byte {i} flipped"), bad));
        }
    }
    all_refused(&fmu, &candidates);
}

#[test]
fn extended_empty_and_random_serialized_states_are_refused() {
    let log = Log::default();
    let (fmu, bytes) = stepped_with_bytes(&log);
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut candidates = vec![
        (
            "one zero byte appended".to_string(),
            [&bytes[..], &[0]].concat(),
        ),
        (
            "eight bytes appended".to_string(),
            [&bytes[..], &[7; 8]].concat(),
        ),
        ("doubled".to_string(), bytes.repeat(2)),
        (
            "a megabyte appended".to_string(),
            [&bytes[..], &rng.bytes(1 << 20)].concat(),
        ),
        (
            "a zero byte prepended".to_string(),
            [&[0], &bytes[..]].concat(),
        ),
        ("all zeros".to_string(), vec![0; bytes.len()]),
        ("all ones".to_string(), vec![0xff; bytes.len()]),
        ("one byte".to_string(), vec![b'T']),
        ("the magic only".to_string(), b"TETHERST".to_vec()),
    ];
    for k in 0..64 {
        let n = (rng.next() % 3000) as usize + 1;
        candidates.push((format!("random {k} ({n} bytes)"), rng.bytes(n)));
        let mut with_magic = rng.bytes(n + 40);
        with_magic[..8].copy_from_slice(b"TETHERST");
        candidates.push((format!("magic + random {k}"), with_magic));
    }
    all_refused(&fmu, &candidates);

    // Empty: a size of 0, with a null and with a valid pointer.
    for ptr in [std::ptr::null(), bytes.as_ptr() as *const fmi2Byte] {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let mut slot: fmi2FMUstate = std::ptr::null_mut();
        let before = log.len();
        // SAFETY: nothing may be read with a size of 0; `slot` is writable.
        let s = unsafe { fmi2DeSerializeFMUstate(fmu.c, ptr, 0, &mut slot) };
        assert!(slot.is_null());
        refused(&fmu, before, s, "fmi2DeSerializeFMUstate", &["refused"]);
    }
}

/// Reseals a payload edited by `edit` with a correct envelope and checksum, so that the
/// decoder behind the checksum is tested.
fn resealed(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut payload = tether::bytes::unframe(&guid(), bytes)
        .expect("a valid state")
        .to_vec();
    edit(&mut payload);
    tether::bytes::frame(&guid(), &payload)
}

/// Recomputes the checksum of a whole envelope after a header edit.
fn rechecksum(mut bytes: Vec<u8>) -> Vec<u8> {
    let n = bytes.len() - 8;
    let sum = tether::bytes::fnv1a(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    bytes
}

#[test]
fn resealed_corrupt_payloads_are_refused() {
    let log = Log::default();
    let (fmu, bytes) = stepped_with_bytes(&log);
    // Sanity: resealing the unchanged payload gives back the same bytes.
    assert_eq!(resealed(&bytes, |_| {}), bytes);
    let f64_at = |p: &mut Vec<u8>, at: usize, x: f64| {
        p[at..at + 8].copy_from_slice(&x.to_le_bytes());
    };
    // Payload layout: state (u64), segments (u64), 12 Real parameters, atmosphere (u64),
    // planar (u8), init mode (u64), max steps (u64), method (u64), 13 inputs, ...
    let params = 16;
    // ... method, then model.tether (u64), tether.axial_stiffness and tether.axial_damping.
    let inputs = params + 12 * 8 + 8 + 1 + 8 + 8 + 8 + 8 + 2 * 8;
    let mut candidates: Vec<(String, Vec<u8>)> = vec![
        (
            "unknown state 3".into(),
            resealed(&bytes, |p| p[..8].copy_from_slice(&3u64.to_le_bytes())),
        ),
        (
            "state StepInProgress".into(),
            resealed(&bytes, |p| p[..8].copy_from_slice(&8u64.to_le_bytes())),
        ),
        (
            "state Fatal".into(),
            resealed(&bytes, |p| p[..8].copy_from_slice(&256u64.to_le_bytes())),
        ),
        (
            "0 segments".into(),
            resealed(&bytes, |p| p[8..16].copy_from_slice(&0u64.to_le_bytes())),
        ),
        (
            "u64::MAX segments".into(),
            resealed(&bytes, |p| {
                p[8..16].copy_from_slice(&u64::MAX.to_le_bytes())
            }),
        ),
        (
            "negative length".into(),
            resealed(&bytes, |p| f64_at(p, params, -550.0)),
        ),
        (
            "NaN body mass".into(),
            resealed(&bytes, |p| f64_at(p, params + 5 * 8, f64::NAN)),
        ),
        (
            "negative body mass".into(),
            resealed(&bytes, |p| f64_at(p, params + 5 * 8, -18.0)),
        ),
        (
            "tolerance 1e-20".into(),
            resealed(&bytes, |p| f64_at(p, params + 9 * 8, 1e-20)),
        ),
        (
            "atmosphere 9".into(),
            resealed(&bytes, |p| {
                p[params + 96..params + 104].copy_from_slice(&9u64.to_le_bytes())
            }),
        ),
        (
            "planar byte 2".into(),
            resealed(&bytes, |p| p[params + 104] = 2),
        ),
        (
            "solver.method 4".into(),
            resealed(&bytes, |p| {
                p[inputs - 32..inputs - 24].copy_from_slice(&4u64.to_le_bytes())
            }),
        ),
        (
            "model.tether 4".into(),
            resealed(&bytes, |p| {
                p[inputs - 24..inputs - 16].copy_from_slice(&4u64.to_le_bytes())
            }),
        ),
        (
            "NaN tether.axial_damping".into(),
            resealed(&bytes, |p| f64_at(p, inputs - 8, f64::NAN)),
        ),
        (
            "NaN airship.x".into(),
            resealed(&bytes, |p| f64_at(p, inputs, f64::NAN)),
        ),
        (
            "infinite wind.vz".into(),
            resealed(&bytes, |p| f64_at(p, inputs + 11 * 8, f64::INFINITY)),
        ),
        ("one trailing byte".into(), resealed(&bytes, |p| p.push(0))),
        (
            "last byte missing".into(),
            resealed(&bytes, |p| {
                p.pop();
            }),
        ),
        (
            "half the payload".into(),
            resealed(&bytes, |p| p.truncate(p.len() / 2)),
        ),
        ("empty payload".into(), resealed(&bytes, |p| p.clear())),
        (
            "another GUID".into(),
            tether::bytes::frame(
                "{00000000-0000-0000-0000-000000000000}",
                tether::bytes::unframe(&guid(), &bytes).unwrap(),
            ),
        ),
        ("the previous layout version".into(), {
            let mut b = bytes.clone();
            b[8..16].copy_from_slice(&(tether::bytes::VERSION - 1).to_le_bytes());
            rechecksum(b)
        }),
        ("another layout version".into(), {
            let mut b = bytes.clone();
            b[8..16].copy_from_slice(&(tether::bytes::VERSION + 1).to_le_bytes());
            rechecksum(b)
        }),
        ("GUID length u64::MAX".into(), {
            let mut b = bytes.clone();
            b[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
            rechecksum(b)
        }),
        ("payload length u64::MAX".into(), {
            let mut b = bytes.clone();
            let at = 24 + guid().len();
            b[at..at + 8].copy_from_slice(&u64::MAX.to_le_bytes());
            rechecksum(b)
        }),
    ];
    let mut rng = Rng(42);
    for k in 0..32 {
        let n = (rng.next() % 2000) as usize;
        candidates.push((
            format!("resealed random payload {k} ({n} bytes)"),
            tether::bytes::frame(&guid(), &rng.bytes(n)),
        ));
    }
    all_refused(&fmu, &candidates);
}

#[test]
fn resealed_payloads_with_random_tails_never_panic() {
    // Keep the head (state and parameters) and overwrite bytes at random positions behind it:
    // the decoder may accept a consistent state or refuse it, but never panic, and an
    // accepted state must be usable.
    let log = Log::default();
    let (fmu, bytes) = stepped_with_bytes(&log);
    let payload_len = tether::bytes::unframe(&guid(), &bytes).unwrap().len();
    let mut rng = Rng(7);
    let mut accepted = 0;
    for k in 0..300 {
        let candidate = resealed(&bytes, |p| {
            for _ in 0..1 + rng.next() % 3 {
                let at = 137 + (rng.next() as usize) % (payload_len - 137);
                p[at] = rng.next() as u8;
            }
        });
        let mut slot: fmi2FMUstate = std::ptr::null_mut();
        let before = log.len();
        let s = fmu.deserialize(&candidate, &mut slot);
        log.sane_since(before);
        if s == FMI2_OK {
            accepted += 1;
            assert_eq!(fmu.set_state(slot), FMI2_OK, "{k}");
            let s = fmu.step(0.1, 0.01);
            assert!((0..=3).contains(&s), "{k}: status {s}");
            log.sane_since(before);
            assert_eq!(fmu.free_state(&mut slot), FMI2_OK);
            assert_eq!(fmu.reset(), FMI2_OK);
        } else {
            assert_eq!(s, FMI2_ERROR, "{k}");
            assert!(slot.is_null());
            assert_eq!(
                log.since(before)[0].status,
                FMI2_ERROR,
                "{k}: a refusal is logged"
            );
        }
    }
    eprintln!("random tails: {accepted} of 300 accepted");
    log.sane();
}

#[test]
fn another_instances_valid_state_is_accepted() {
    let other_log = Log::default();
    let (other, bytes) = stepped_with_bytes(&other_log);
    let expected = other.reals(&OUTPUTS);
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Instantiated);
    let mut slot: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        fmu.deserialize(&bytes, &mut slot),
        FMI2_OK,
        "log:\n{}",
        log.dump()
    );
    assert!(!slot.is_null());
    assert_eq!(fmu.set_state(slot), FMI2_OK);
    assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&expected));
    assert_eq!(fmu.real(Vr::WindVx), 3.0);
    // It continues exactly as the other instance does.
    assert_eq!(fmu.step(0.1, 0.1), FMI2_OK);
    assert_eq!(other.step(0.1, 0.1), FMI2_OK);
    assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&other.reals(&OUTPUTS)));
    // Deserializing into the existing state updates it in place.
    let mut same = slot;
    assert_eq!(fmu.deserialize(&bytes, &mut same), FMI2_OK);
    assert_eq!(same, slot);
    // Our own serialization of it gives the same bytes back.
    assert_eq!(fmu.serialize(slot), bytes);
    assert_eq!(fmu.free_state(&mut slot), FMI2_OK);
    log.sane();
    other_log.sane();
}

#[test]
fn serializing_into_a_wrong_size_is_refused() {
    for delta in [-1isize, 1, isize::MIN] {
        let log = Log::default();
        let fmu = at_stage(&log, Stage::StepComplete);
        let state = some_state(&fmu);
        let n = fmu.serialize(state).len();
        let size = if delta == isize::MIN {
            0
        } else {
            n.wrapping_add_signed(delta)
        };
        let mut buffer = vec![0u8; n + 1];
        let before = log.len();
        // SAFETY: the buffer has n + 1 >= size writable bytes.
        let s = unsafe {
            fmi2SerializeFMUstate(fmu.c, state, buffer.as_mut_ptr() as *mut fmi2Byte, size)
        };
        let e = check_refusal(&fmu, before, s, "fmi2SerializeFMUstate", &["size"]);
        assert!(e.message.contains(&n.to_string()), "{}", e.message);
        assert!(buffer.iter().all(|&b| b == 0), "nothing written");
        assert_error_state_then_reset(&fmu);
    }
}

// ---------------------------------------------------------------------------------------------
// B. Random call sequences against a model of the state machine
// ---------------------------------------------------------------------------------------------

mod sequences {
    use std::fmt::Debug;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    use tether::fmi::instance::{State, mask};
    use tether::variables::{Causality, Initial, Type, VARIABLES, Variability, Variable};

    use super::*;

    /// How the arrays of a get or set are passed.
    #[derive(Clone, Copy, Debug)]
    enum Arrays {
        /// Both valid, count = number of elements.
        Exact,
        /// Both valid, a smaller count.
        Fewer(usize),
        /// vr[] null with this count (value[] valid and long enough).
        NullVr(usize),
        /// value[] null with this count (vr[] valid and long enough).
        NullValue(usize),
        /// Both null with this count.
        BothNull(usize),
    }

    impl Arrays {
        /// (count, vr[] null, value[] null) for `len` elements.
        fn resolve(self, len: usize) -> (usize, bool, bool) {
            match self {
                Arrays::Exact => (len, false, false),
                Arrays::Fewer(k) => (k.min(len), false, false),
                Arrays::NullVr(n) => (n, true, false),
                Arrays::NullValue(n) => (n, false, true),
                Arrays::BothNull(n) => (n, true, true),
            }
        }
    }

    /// The current communication point a step passes.
    #[derive(Clone, Copy, Debug)]
    enum When {
        Right,
        /// Within the FMU's tolerance of the right time.
        Near,
        /// One second off.
        Off,
        NaN,
    }

    /// Which FMU state pointer a call passes.
    #[derive(Clone, Copy, Debug)]
    enum Pick {
        /// The pointer in slot i (null, live or dangling).
        Slot(usize),
        /// The i-th (modulo) live state, if any (else slot 0).
        Live(usize),
        /// An address freed earlier (if any; else junk).
        Freed(usize),
        /// A pointer to memory that is not a state.
        Junk,
        /// A null slot pointer (for get and free) or a null state (for set).
        Null,
    }

    /// Damage done to a serialized state before it is read back.
    #[derive(Clone, Copy, Debug)]
    enum Damage {
        None,
        /// Keep this fraction (per mille) of the bytes.
        Truncate(u16),
        /// Flip bit `1` of byte `0` (modulo the length).
        Flip(usize, u8),
        /// Append this many bytes.
        Extend(u8),
        Empty,
        /// Random bytes of this length from this seed.
        Random(u64, u16),
        /// Ask fmi2SerializeFMUstate to write one byte less (true) or more.
        WrongSize(bool),
    }

    #[derive(Clone, Debug)]
    enum Op {
        Setup(f64),
        Enter,
        Exit,
        Terminate,
        /// fmi2Reset, then the small segment count and step budget again, and (if true)
        /// back to StepComplete.
        Reset(i32, bool),
        Cancel,
        Step(When, f64),
        GetReal(Vec<u32>, Arrays),
        GetInteger(Vec<u32>, Arrays),
        GetBoolean(Vec<u32>, Arrays),
        SetReal(Vec<(u32, f64)>, Arrays),
        SetInteger(Vec<(u32, i32)>, Arrays),
        SetBoolean(Vec<(u32, i32)>, Arrays),
        GetState(Pick),
        SetState(Pick),
        FreeState(Pick),
        /// Serialize a state, damage it, deserialize into a slot.
        SerDe(Pick, usize, Damage),
        LastTime,
        /// What a well-behaved master would do next: enter or exit initialization mode, step
        /// (0.01 s) or reset; keeps sequences going deep between hostile calls.
        Advance,
        /// fmi2SetInteger of solver.max_steps: a small budget makes steps fail (fmi2Discard).
        Budget(i32),
    }

    const SLOTS: usize = 4;
    const N_VARS: u32 = VARIABLES.len() as u32;

    fn arrays() -> impl Strategy<Value = Arrays> {
        prop_oneof![
            16 => Just(Arrays::Exact),
            1 => (0usize..3).prop_map(Arrays::Fewer),
            1 => (0usize..3).prop_map(Arrays::NullVr),
            1 => (0usize..3).prop_map(Arrays::NullValue),
            1 => (0usize..3).prop_map(Arrays::BothNull),
        ]
    }

    /// A value reference: mostly from `favoured`, sometimes any valid one, sometimes none.
    fn vr_from(favoured: &'static [u32]) -> impl Strategy<Value = u32> {
        prop_oneof![
            6 => prop::sample::select(favoured),
            3 => 0..N_VARS,
            1 => prop::sample::select(&[N_VARS, 9999, u32::MAX][..]),
        ]
    }

    /// Inputs and the tunable Real parameters.
    const REALS: &[u32] = &[0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 27, 28, 30, 32];
    /// Outputs and locals to read.
    const READS: &[u32] = &[13, 15, 19, 21, 22, 23, 24, 29, 39, 43];
    const INTEGERS: &[u32] = &[34, 35, 36, 38, 42, 44];
    const BOOLEANS: &[u32] = &[37];

    fn real_value() -> impl Strategy<Value = f64> {
        prop_oneof![
            8 => prop::sample::select(&[0.0, 1.0, -1.0, 0.5, 3000.0, 50.0, -0.0][..]),
            2 => prop::sample::select(
                &[
                    f64::NAN,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    1e300,
                    -1e300,
                    1e150,
                    f64::MIN_POSITIVE,
                    -1e-300,
                ][..]
            ),
        ]
    }

    fn integer_value() -> impl Strategy<Value = i32> {
        // Valid segment counts and budgets stay small (<= 12) so steps stay cheap; larger
        // values are beyond every range (> 1e9).
        prop::sample::select(&[i32::MIN, -1, 0, 1, 2, 3, 7, 12, 1_000_000_001, i32::MAX][..])
    }

    fn pick() -> impl Strategy<Value = Pick> {
        prop_oneof![
            4 => (0..SLOTS).prop_map(Pick::Slot),
            6 => (0usize..8).prop_map(Pick::Live),
            2 => (0usize..8).prop_map(Pick::Freed),
            1 => Just(Pick::Junk),
            1 => Just(Pick::Null),
        ]
    }

    fn damage() -> impl Strategy<Value = Damage> {
        prop_oneof![
            4 => Just(Damage::None),
            1 => (0u16..1000).prop_map(Damage::Truncate),
            2 => (any::<usize>(), 0u8..8).prop_map(|(i, b)| Damage::Flip(i, b)),
            1 => (1u8..=16).prop_map(Damage::Extend),
            1 => Just(Damage::Empty),
            1 => (any::<u64>(), 1u16..3000).prop_map(|(s, n)| Damage::Random(s, n)),
            1 => any::<bool>().prop_map(Damage::WrongSize),
        ]
    }

    fn op() -> impl Strategy<Value = Op> {
        let steps =
            prop::sample::select(&[1e-6, 0.01, 0.01, 0.01, 0.5, 0.5, 0.0, -1.0, f64::NAN][..]);
        let when = prop_oneof![
            8 => Just(When::Right),
            1 => Just(When::Near),
            1 => Just(When::Off),
            1 => Just(When::NaN),
        ];
        prop_oneof![
            2 => prop::sample::select(&[0.0, 0.0, 2.5, f64::NAN, f64::NEG_INFINITY][..])
                .prop_map(Op::Setup),
            3 => Just(Op::Enter),
            3 => Just(Op::Exit),
            30 => Just(Op::Advance),
            3 => prop::sample::select(&[1, 2, 500][..]).prop_map(Op::Budget),
            2 => Just(Op::Terminate),
            3 => (3i32..=12, any::<bool>()).prop_map(|(n, again)| Op::Reset(n, again)),
            1 => Just(Op::Cancel),
            12 => (when, steps).prop_map(|(w, h)| Op::Step(w, h)),
            3 => (prop::collection::vec(vr_from(READS), 0..4), arrays())
                .prop_map(|(v, a)| Op::GetReal(v, a)),
            2 => (prop::collection::vec(vr_from(INTEGERS), 0..3), arrays())
                .prop_map(|(v, a)| Op::GetInteger(v, a)),
            1 => (prop::collection::vec(vr_from(BOOLEANS), 0..3), arrays())
                .prop_map(|(v, a)| Op::GetBoolean(v, a)),
            5 => (
                prop::collection::vec((vr_from(REALS), real_value()), 1..4),
                arrays()
            )
                .prop_map(|(p, a)| Op::SetReal(p, a)),
            2 => (
                prop::collection::vec((vr_from(INTEGERS), integer_value()), 1..3),
                arrays()
            )
                .prop_map(|(p, a)| Op::SetInteger(p, a)),
            1 => (
                prop::collection::vec(
                    (vr_from(BOOLEANS), prop::sample::select(&[0, 1, -1, 2][..])),
                    1..3
                ),
                arrays()
            )
                .prop_map(|(p, a)| Op::SetBoolean(p, a)),
            4 => pick().prop_map(Op::GetState),
            3 => pick().prop_map(Op::SetState),
            2 => pick().prop_map(Op::FreeState),
            4 => (pick(), 0..SLOTS, damage()).prop_map(|(a, b, d)| Op::SerDe(a, b, d)),
            1 => Just(Op::LastTime),
        ]
    }

    /// The statuses a call may return, as a bit set.
    #[derive(Clone, Copy, PartialEq)]
    struct Expect(u8);

    impl Debug for Expect {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            let names = [
                "fmi2OK",
                "fmi2Warning",
                "fmi2Discard",
                "fmi2Error",
                "fmi2Fatal",
            ];
            let allowed: Vec<_> = (0..5).filter(|s| self.0 & (1 << s) != 0).collect();
            let allowed: Vec<_> = allowed.iter().map(|&s| names[s]).collect();
            write!(f, "{}", allowed.join(" or "))
        }
    }

    const OK: Expect = Expect(1 << FMI2_OK);
    const ERR: Expect = Expect(1 << FMI2_ERROR);
    const OK_OR_ERR: Expect = Expect(1 << FMI2_OK | 1 << FMI2_ERROR);
    /// A legal step: done, done with warnings, or not possible (fmi2Discard).
    const STEPPED: Expect = Expect(1 << FMI2_OK | 1 << FMI2_WARNING | 1 << FMI2_DISCARD);

    impl Expect {
        fn allows(self, s: fmi2Status) -> bool {
            (0..=4).contains(&s) && self.0 & (1 << s) != 0
        }
    }

    /// What an FMU state holds, as far as the model is concerned.
    #[derive(Clone, Copy, Debug)]
    struct Saved {
        state: State,
        time: Option<f64>,
        start: f64,
    }

    #[derive(Clone, Copy, Debug, PartialEq)]
    enum Kind {
        Real,
        Integer,
        Boolean,
    }

    fn kind(v: &Variable) -> Kind {
        match v.ty {
            Type::Real => Kind::Real,
            Type::Integer => Kind::Integer,
            Type::Boolean => Kind::Boolean,
        }
    }

    fn in_range(v: &Variable, x: f64) -> bool {
        x.is_finite()
            && x >= v.min.unwrap_or(f64::NEG_INFINITY)
            && x <= v.max.unwrap_or(f64::INFINITY)
    }

    /// Totals over all sequences, for the report.
    pub static SEQUENCES: AtomicUsize = AtomicUsize::new(0);
    pub static CALLS: AtomicUsize = AtomicUsize::new(0);
    pub static STEPS_DONE: AtomicUsize = AtomicUsize::new(0);
    /// Calls by returned status (0..=4; 5: anything else).
    pub static STATUSES: [AtomicUsize; 6] = [const { AtomicUsize::new(0) }; 6];

    /// The live FMU states by address, in the order they were made (so that picks do not
    /// depend on where the allocator put them, and a seed gives the same run every time).
    #[derive(Default)]
    struct Live(Vec<(usize, Saved)>);

    impl Live {
        fn len(&self) -> usize {
            self.0.len()
        }
        fn contains_key(&self, address: &usize) -> bool {
            self.0.iter().any(|(a, _)| a == address)
        }
        fn get(&self, address: usize) -> Saved {
            self.0
                .iter()
                .find(|(a, _)| *a == address)
                .map(|(_, s)| *s)
                .expect("a live state")
        }
        fn insert(&mut self, address: usize, saved: Saved) {
            match self.0.iter_mut().find(|(a, _)| *a == address) {
                Some(entry) => entry.1 = saved,
                None => self.0.push((address, saved)),
            }
        }
        fn remove(&mut self, address: &usize) {
            self.0.retain(|(a, _)| a != address);
        }
        fn keys(&self) -> Vec<usize> {
            self.0.iter().map(|(a, _)| *a).collect()
        }
    }

    /// One instance under test with the model's view of it.
    struct Harness<'a> {
        fmu: Fmu<'a>,
        /// The model's state of the state machine.
        state: State,
        /// The FMU's time where the model knows it (always in StepComplete).
        time: Option<f64>,
        /// The start time set up.
        start: f64,
        /// Live FMU states by address.
        live: Live,
        slots: [fmi2FMUstate; SLOTS],
        freed: Vec<usize>,
        junk: Box<[u64; 16]>,
        calls: usize,
        trace: Vec<String>,
    }

    impl<'a> Harness<'a> {
        fn new(log: &'a Log, segments: i32, stage: u8) -> Self {
            let fmu = Fmu::new(log, "hostile");
            let mut h = Harness {
                fmu,
                state: State::Instantiated,
                time: None,
                start: 0.0,
                live: Live::default(),
                slots: [std::ptr::null_mut(); SLOTS],
                freed: Vec::new(),
                junk: Box::new([0x0bad_cafe; 16]),
                calls: 1,
                trace: vec!["fmi2Instantiate".into()],
            };
            h.small(segments);
            let before = h.fmu.log.len();
            let s = h.fmu.set_real(&[(Vr::AirshipZ, 3000.0)]);
            h.check("fmi2SetReal", before, s, OK, &"airship.z = 3000");
            // Two live FMU states to start with: one of the fresh instance, one at the stage.
            h.get_state(Pick::Slot(0));
            match stage {
                0 => {}
                1 => h.enter("start"),
                _ => h.initialize("start"),
            }
            h.get_state(Pick::Slot(1));
            h
        }

        fn enter(&mut self, what: &str) {
            let before = self.fmu.log.len();
            let s = self.fmu.enter_init();
            self.check("fmi2EnterInitializationMode", before, s, OK, &what);
            self.state = State::InitializationMode;
        }

        /// From Instantiated to StepComplete, asserting success.
        fn initialize(&mut self, what: &str) {
            self.enter(what);
            let before = self.fmu.log.len();
            let s = self.fmu.exit_init();
            self.check("fmi2ExitInitializationMode", before, s, OK, &what);
            self.state = State::StepComplete;
            self.time = Some(self.start);
        }

        /// The small segment count and step budget that keep steps cheap.
        fn small(&mut self, segments: i32) {
            let before = self.fmu.log.len();
            let s = self
                .fmu
                .set_integer(&[(Vr::TetherSegments, segments), (Vr::SolverMaxSteps, 500)]);
            self.check("fmi2SetInteger", before, s, OK, &("small", segments));
        }

        fn allowed(&self, m: u32) -> bool {
            self.state as u32 & m != 0
        }

        fn dump(&self) -> String {
            let lines = self.fmu.log.entries();
            let tail = &lines[lines.len().saturating_sub(12)..];
            format!(
                "model state {:?}, time {:?}, start {}, live states {}\ncalls:\n  {}\nlast log lines:\n{}",
                self.state,
                self.time,
                self.start,
                self.live.len(),
                self.trace.join("\n  "),
                tail.iter()
                    .map(|e| format!("  status {}: {}", e.status, e.message))
                    .collect::<Vec<_>>()
                    .join("\n")
            )
        }

        /// Checks one call's status and log lines, and moves the model to Error or Fatal on
        /// those statuses.
        #[track_caller]
        fn check(
            &mut self,
            function: &str,
            before: usize,
            s: fmi2Status,
            expect: Expect,
            what: &dyn Debug,
        ) {
            self.calls += 1;
            let bucket = if (0..=4).contains(&s) { s as usize } else { 5 };
            STATUSES[bucket].fetch_add(1, Ordering::Relaxed);
            self.trace.push(format!("{function} {what:?} -> {s}"));
            assert!(
                (0..=4).contains(&s),
                "{function}: status {s} is not an fmi2Status\n{}",
                self.dump()
            );
            assert!(
                expect.allows(s),
                "{function} {what:?}: status {s}, the model expects {expect:?}\n{}",
                self.dump()
            );
            let lines = self.fmu.log.since(before);
            for e in &lines {
                assert!(
                    !e.message.contains("internal error (panic"),
                    "{function}: a caught panic: {}\n{}",
                    e.message,
                    self.dump()
                );
                assert!(printf_safe(&e.raw), "unsafe format {:?}", e.raw);
                assert_eq!(e.instance, "hostile");
            }
            if s != FMI2_OK {
                assert!(
                    lines
                        .iter()
                        .any(|e| e.status == s && e.message.starts_with(&format!("{function}: "))),
                    "{function}: status {s} without a log line of that status naming it\n{}",
                    self.dump()
                );
            } else {
                assert!(
                    lines.iter().all(|e| e.status == FMI2_OK),
                    "{function}: fmi2OK with problems logged\n{}",
                    self.dump()
                );
            }
            match s {
                FMI2_ERROR => self.state = State::Error,
                FMI2_FATAL => self.state = State::Fatal,
                _ => {}
            }
        }

        fn settable(&self, v: &Variable) -> bool {
            let before_init = matches!(self.state, State::Instantiated | State::InitializationMode);
            match (v.causality, v.variability) {
                (Causality::Input, _) => true,
                (Causality::Parameter, Variability::Tunable) => true,
                (Causality::Parameter, _) => before_init,
                (Causality::Output, _) => v.initial == Some(Initial::Exact) && before_init,
                _ => false,
            }
        }

        /// The prediction for a get of `vrs` (the first `n`) of type `want`.
        fn predict_get(&self, want: Kind, vrs: &[u32], n: usize, null: bool) -> Expect {
            if !self.allowed(mask::GET) {
                return ERR;
            }
            if n == 0 {
                return OK;
            }
            if null {
                return ERR;
            }
            let running = matches!(
                self.state,
                State::StepComplete | State::StepFailed | State::Terminated
            );
            for &vr in &vrs[..n] {
                let Some(v) = VARIABLES.get(vr as usize) else {
                    return ERR;
                };
                if kind(v) != want {
                    return ERR;
                }
                let computed = matches!(v.causality, Causality::Output | Causality::Local);
                if computed && !running {
                    // Reading it builds the simulation, which the parameters may not allow.
                    return OK_OR_ERR;
                }
            }
            OK
        }

        /// The prediction for a set; `valid(v, i)` says whether the i-th value fits `v`.
        fn predict_set(
            &self,
            want: Kind,
            vrs: &[u32],
            n: usize,
            null: bool,
            valid: impl Fn(&Variable, usize) -> bool,
        ) -> Expect {
            if !self.allowed(mask::SET) {
                return ERR;
            }
            if n == 0 {
                return OK;
            }
            if null {
                return ERR;
            }
            for (i, &vr) in vrs[..n].iter().enumerate() {
                let Some(v) = VARIABLES.get(vr as usize) else {
                    return ERR;
                };
                if kind(v) != want || !self.settable(v) || !valid(v, i) {
                    return ERR;
                }
            }
            OK
        }

        /// The pointer a pick passes as a state (not as a slot).
        fn state_for(&self, p: Pick) -> fmi2FMUstate {
            match p {
                Pick::Slot(i) => self.slots[i],
                Pick::Live(i) => {
                    let live = self.live.keys();
                    live.get(i % live.len().max(1))
                        .map_or(self.slots[0], |&a| a as fmi2FMUstate)
                }
                Pick::Freed(j) if !self.freed.is_empty() => {
                    self.freed[j % self.freed.len()] as fmi2FMUstate
                }
                Pick::Freed(_) | Pick::Junk => self.junk.as_ptr() as fmi2FMUstate,
                Pick::Null => std::ptr::null_mut(),
            }
        }

        fn is_live(&self, state: fmi2FMUstate) -> bool {
            !state.is_null() && self.live.contains_key(&(state as usize))
        }

        fn snapshot(&self) -> Saved {
            Saved {
                state: self.state,
                time: self.time,
                start: self.start,
            }
        }

        /// Records a state the FMU made or updated at `address`.
        #[track_caller]
        fn made(&mut self, old: fmi2FMUstate, new: fmi2FMUstate, saved: Saved) {
            assert!(!new.is_null(), "no state returned\n{}", self.dump());
            if self.is_live(old) {
                assert_eq!(
                    old,
                    new,
                    "a live state must be updated in place\n{}",
                    self.dump()
                );
            } else {
                assert!(
                    !self.is_live(new),
                    "a new state at the address of a live one\n{}",
                    self.dump()
                );
            }
            self.live.insert(new as usize, saved);
        }

        fn run(&mut self, op: &Op) {
            let log = self.fmu.log;
            let before = log.len();
            let c = self.fmu.c;
            match op {
                Op::Setup(start) => {
                    let expect = if !self.allowed(mask::SETUP_EXPERIMENT) || !start.is_finite() {
                        ERR
                    } else {
                        OK
                    };
                    let s = self.fmu.setup(*start);
                    self.check("fmi2SetupExperiment", before, s, expect, op);
                    if s == FMI2_OK {
                        self.start = *start;
                    }
                }
                Op::Enter => {
                    let expect = if self.allowed(mask::ENTER_INITIALIZATION_MODE) {
                        OK
                    } else {
                        ERR
                    };
                    let s = self.fmu.enter_init();
                    self.check("fmi2EnterInitializationMode", before, s, expect, op);
                    if s == FMI2_OK {
                        self.state = State::InitializationMode;
                    }
                }
                Op::Exit => {
                    let expect = if self.allowed(mask::EXIT_INITIALIZATION_MODE) {
                        OK_OR_ERR
                    } else {
                        ERR
                    };
                    let s = self.fmu.exit_init();
                    self.check("fmi2ExitInitializationMode", before, s, expect, op);
                    if s == FMI2_OK {
                        self.state = State::StepComplete;
                        self.time = Some(self.start);
                    }
                }
                Op::Terminate => {
                    let expect = if self.allowed(mask::TERMINATE) {
                        OK
                    } else {
                        ERR
                    };
                    let s = self.fmu.terminate();
                    self.check("fmi2Terminate", before, s, expect, op);
                    if s == FMI2_OK {
                        self.state = State::Terminated;
                    }
                }
                Op::Reset(segments, again) => {
                    self.reset(*segments);
                    if *again {
                        self.initialize("again");
                    }
                }
                Op::Cancel => {
                    // SAFETY: live instance.
                    let s = unsafe { fmi2CancelStep(c) };
                    self.check("fmi2CancelStep", before, s, ERR, op);
                }
                Op::Step(when, h) => {
                    let now = self.time.unwrap_or(0.0);
                    let t = match when {
                        When::Right => now,
                        // Within a master clock's round-off (the FMU allows 16 ulps).
                        When::Near => now + 4.0 * f64::EPSILON * now.abs().max(1.0),
                        When::Off => now + 1.0,
                        When::NaN => f64::NAN,
                    };
                    let size_ok = *h > 0.0 && h.is_finite();
                    let expect = if !self.allowed(mask::DO_STEP)
                        || !size_ok
                        || matches!(when, When::Off | When::NaN)
                    {
                        ERR
                    } else {
                        assert!(self.time.is_some(), "StepComplete without a time");
                        STEPPED
                    };
                    let s = self.fmu.step(t, *h);
                    self.check("fmi2DoStep", before, s, expect, op);
                    match s {
                        FMI2_OK | FMI2_WARNING => {
                            // The FMU takes the master's point as its time.
                            self.time = Some(t + h);
                            STEPS_DONE.fetch_add(1, Ordering::Relaxed);
                            // A step that succeeded leaves finite outputs.
                            let before = self.fmu.log.len();
                            let (s, out) = self.fmu.get_real_raw(&OUTPUTS.map(vr));
                            self.check("fmi2GetReal", before, s, OK, &"outputs after a step");
                            assert!(
                                out.iter().all(|x| x.is_finite()),
                                "non-finite outputs after fmi2DoStep returned {s}: {out:?}\n{}",
                                self.dump()
                            );
                        }
                        FMI2_DISCARD => {
                            self.state = State::StepFailed;
                            self.time = None;
                        }
                        _ => {}
                    }
                }
                Op::GetReal(vrs, arrays) => {
                    let (n, vr_null, value_null) = arrays.resolve(vrs.len());
                    let expect = self.predict_get(Kind::Real, vrs, n, vr_null || value_null);
                    let len = n.max(vrs.len());
                    let mut v = vrs.clone();
                    v.resize(len, 0);
                    let mut out = vec![-7.5f64; len + 1];
                    let vp = if vr_null {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    let op_ = if value_null {
                        std::ptr::null_mut()
                    } else {
                        out.as_mut_ptr()
                    };
                    // SAFETY: non-null arrays hold at least n elements.
                    let s = unsafe { fmi2GetReal(c, vp, n, op_) };
                    self.check("fmi2GetReal", before, s, expect, op);
                    if !value_null {
                        assert!(
                            out[n..].iter().all(|&x| x == -7.5),
                            "written past the count\n{}",
                            self.dump()
                        );
                    }
                }
                Op::GetInteger(vrs, arrays) => {
                    let (n, vr_null, value_null) = arrays.resolve(vrs.len());
                    let expect = self.predict_get(Kind::Integer, vrs, n, vr_null || value_null);
                    let len = n.max(vrs.len());
                    let mut v = vrs.clone();
                    v.resize(len, 34);
                    let mut out = vec![-77i32; len + 1];
                    let vp = if vr_null {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    let op_ = if value_null {
                        std::ptr::null_mut()
                    } else {
                        out.as_mut_ptr()
                    };
                    // SAFETY: non-null arrays hold at least n elements.
                    let s = unsafe { fmi2GetInteger(c, vp, n, op_) };
                    self.check("fmi2GetInteger", before, s, expect, op);
                    if !value_null {
                        assert!(out[n..].iter().all(|&x| x == -77), "written past the count");
                    }
                }
                Op::GetBoolean(vrs, arrays) => {
                    let (n, vr_null, value_null) = arrays.resolve(vrs.len());
                    let expect = self.predict_get(Kind::Boolean, vrs, n, vr_null || value_null);
                    let len = n.max(vrs.len());
                    let mut v = vrs.clone();
                    v.resize(len, 37);
                    let mut out = vec![-77i32; len + 1];
                    let vp = if vr_null {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    let op_ = if value_null {
                        std::ptr::null_mut()
                    } else {
                        out.as_mut_ptr()
                    };
                    // SAFETY: non-null arrays hold at least n elements.
                    let s = unsafe { fmi2GetBoolean(c, vp, n, op_) };
                    self.check("fmi2GetBoolean", before, s, expect, op);
                    if s == FMI2_OK && !value_null {
                        assert!(
                            out[..n].iter().all(|&b| b == FMI2_TRUE || b == FMI2_FALSE),
                            "a Boolean must be fmi2True or fmi2False: {out:?}"
                        );
                    }
                }
                Op::SetReal(pairs, arrays) => {
                    let (n, vr_null, value_null) = arrays.resolve(pairs.len());
                    let len = n.max(pairs.len());
                    let (mut v, mut x): (Vec<u32>, Vec<f64>) = pairs.iter().copied().unzip();
                    let expect =
                        self.predict_set(Kind::Real, &v, n, vr_null || value_null, |var, i| {
                            // Inputs and parameters alike: finite and in the declared range.
                            in_range(var, x[i])
                        });
                    v.resize(len, 0);
                    x.resize(len, 0.0);
                    let vp = if vr_null {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    let xp = if value_null {
                        std::ptr::null()
                    } else {
                        x.as_ptr()
                    };
                    // SAFETY: non-null arrays hold at least n elements.
                    let s = unsafe { fmi2SetReal(c, vp, n, xp) };
                    self.check("fmi2SetReal", before, s, expect, op);
                }
                Op::SetInteger(pairs, arrays) => {
                    let (n, vr_null, value_null) = arrays.resolve(pairs.len());
                    let len = n.max(pairs.len());
                    let (mut v, mut x): (Vec<u32>, Vec<i32>) = pairs.iter().copied().unzip();
                    let expect =
                        self.predict_set(Kind::Integer, &v, n, vr_null || value_null, |var, i| {
                            // Choice parameters declare their codes 1..=len as the range.
                            in_range(var, x[i] as f64)
                        });
                    v.resize(len, 34);
                    x.resize(len, 5);
                    let vp = if vr_null {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    let xp = if value_null {
                        std::ptr::null()
                    } else {
                        x.as_ptr()
                    };
                    // SAFETY: non-null arrays hold at least n elements.
                    let s = unsafe { fmi2SetInteger(c, vp, n, xp) };
                    self.check("fmi2SetInteger", before, s, expect, op);
                }
                Op::SetBoolean(pairs, arrays) => {
                    let (n, vr_null, value_null) = arrays.resolve(pairs.len());
                    let len = n.max(pairs.len());
                    let (mut v, mut x): (Vec<u32>, Vec<i32>) = pairs.iter().copied().unzip();
                    let expect =
                        self.predict_set(Kind::Boolean, &v, n, vr_null || value_null, |_, _| true);
                    v.resize(len, 37);
                    x.resize(len, 0);
                    let vp = if vr_null {
                        std::ptr::null()
                    } else {
                        v.as_ptr()
                    };
                    let xp = if value_null {
                        std::ptr::null()
                    } else {
                        x.as_ptr()
                    };
                    // SAFETY: non-null arrays hold at least n elements.
                    let s = unsafe { fmi2SetBoolean(c, vp, n, xp) };
                    self.check("fmi2SetBoolean", before, s, expect, op);
                }
                Op::GetState(p) => self.get_state(*p),
                Op::SetState(p) => {
                    let state = self.state_for(*p);
                    let expect = if !self.allowed(mask::FMU_STATE) || !self.is_live(state) {
                        ERR
                    } else {
                        OK
                    };
                    let junk = *self.junk;
                    let s = self.fmu.set_state(state);
                    assert_eq!(*self.junk, junk, "junk written");
                    self.check("fmi2SetFMUstate", before, s, expect, op);
                    if s == FMI2_OK {
                        let saved = self.live.get(state as usize);
                        self.state = saved.state;
                        self.time = saved.time;
                        self.start = saved.start;
                    }
                }
                Op::FreeState(p) => self.free_state(*p),
                Op::SerDe(from, into, damage) => self.ser_de(*from, *into, *damage),
                Op::Budget(n) => self.run(&Op::SetInteger(
                    vec![(vr(Vr::SolverMaxSteps), *n)],
                    Arrays::Exact,
                )),
                Op::Advance => match self.state {
                    State::Instantiated => self.run(&Op::Enter),
                    State::InitializationMode => self.run(&Op::Exit),
                    State::StepComplete => self.run(&Op::Step(When::Right, 0.01)),
                    _ => self.run(&Op::Reset(6, false)),
                },
                Op::LastTime => {
                    let mut t = f64::NAN;
                    let expect = if self.allowed(mask::GET_STATUS) {
                        OK
                    } else {
                        ERR
                    };
                    // SAFETY: live instance, writable output.
                    let s = unsafe { fmi2GetRealStatus(c, 2, &mut t) };
                    self.check("fmi2GetRealStatus", before, s, expect, op);
                    if let (FMI2_OK, Some(now)) = (s, self.time) {
                        assert!(
                            (t - now).abs() <= 1e-9 * now.abs().max(1.0),
                            "fmi2LastSuccessfulTime {t}, the model says {now}\n{}",
                            self.dump()
                        );
                    }
                }
            }
        }

        fn reset(&mut self, segments: i32) {
            let before = self.fmu.log.len();
            let expect = if self.allowed(mask::RESET) { OK } else { ERR };
            let s = self.fmu.reset();
            self.check("fmi2Reset", before, s, expect, &("reset", segments));
            assert_eq!(s, FMI2_OK, "fmi2Reset must always recover\n{}", self.dump());
            self.state = State::Instantiated;
            self.time = None;
            self.start = 0.0;
            self.small(segments);
        }

        fn get_state(&mut self, p: Pick) {
            let before = self.fmu.log.len();
            let saved = self.snapshot();
            match p {
                Pick::Null => {
                    // SAFETY: the FMU must check the null slot.
                    let s = unsafe { fmi2GetFMUstate(self.fmu.c, std::ptr::null_mut()) };
                    self.check("fmi2GetFMUstate", before, s, ERR, &p);
                }
                Pick::Slot(_) | Pick::Live(_) | Pick::Freed(_) | Pick::Junk => {
                    // A slot holding null, a live, a freed or a junk pointer.
                    let mut slot = self.state_for(p);
                    let old = slot;
                    let junk = *self.junk;
                    let s = self.fmu.get_state(&mut slot);
                    assert_eq!(*self.junk, junk, "junk written");
                    self.check("fmi2GetFMUstate", before, s, OK, &p);
                    if s == FMI2_OK {
                        self.made(old, slot, saved);
                        if let Pick::Slot(i) = p {
                            self.slots[i] = slot;
                        } else if !self.is_live(old) {
                            // Keep the new state somewhere so it is freed in the end.
                            self.park(slot);
                        }
                    }
                }
            }
        }

        /// Puts a live state into a slot, freeing what the slot held if that was live.
        fn park(&mut self, state: fmi2FMUstate) {
            if let Some(i) = self.slots.iter().position(|s| !self.is_live(*s)) {
                self.slots[i] = state;
            }
            // Otherwise it stays in `live` and is freed at the end.
        }

        fn free_state(&mut self, p: Pick) {
            let before = self.fmu.log.len();
            if let Pick::Null = p {
                // SAFETY: the FMU must check the null slot.
                let s = unsafe { fmi2FreeFMUstate(self.fmu.c, std::ptr::null_mut()) };
                self.check("fmi2FreeFMUstate", before, s, ERR, &p);
                return;
            }
            let mut slot = self.state_for(p);
            let old = slot;
            let expect = if slot.is_null() || self.is_live(slot) {
                OK
            } else {
                ERR
            };
            let s = self.fmu.free_state(&mut slot);
            self.check("fmi2FreeFMUstate", before, s, expect, &p);
            if s == FMI2_OK {
                assert!(slot.is_null(), "a freed state's slot is nulled");
                if !old.is_null() {
                    self.live.remove(&(old as usize));
                    self.freed.push(old as usize);
                }
                if let Pick::Slot(i) = p {
                    self.slots[i] = slot;
                }
            } else {
                assert_eq!(slot, old, "a refused free leaves the slot alone");
            }
        }

        fn ser_de(&mut self, from: Pick, into: usize, damage: Damage) {
            let c = self.fmu.c;
            let state = self.state_for(from);
            let live = self.is_live(state);
            let before = self.fmu.log.len();
            let mut size = usize::MAX;
            // SAFETY: writable size; the FMU checks the state.
            let s = unsafe { fmi2SerializedFMUstateSize(c, state, &mut size) };
            let what = ("size", from);
            self.check(
                "fmi2SerializedFMUstateSize",
                before,
                s,
                if live { OK } else { ERR },
                &what,
            );
            if s != FMI2_OK {
                return;
            }
            let asked = match damage {
                Damage::WrongSize(true) => size - 1,
                Damage::WrongSize(false) => size + 1,
                _ => size,
            };
            let mut bytes = vec![0u8; size + 1];
            let before = self.fmu.log.len();
            // SAFETY: the buffer has size + 1 >= asked writable bytes.
            let s = unsafe {
                fmi2SerializeFMUstate(c, state, bytes.as_mut_ptr() as *mut fmi2Byte, asked)
            };
            let expect = if asked == size { OK } else { ERR };
            self.check(
                "fmi2SerializeFMUstate",
                before,
                s,
                expect,
                &("serialize", asked),
            );
            if s != FMI2_OK {
                return;
            }
            bytes.truncate(size);
            let good = match damage {
                Damage::None => true,
                Damage::Truncate(per_mille) => {
                    bytes.truncate(size * per_mille as usize / 1000);
                    false
                }
                Damage::Flip(i, bit) => {
                    bytes[i % size] ^= 1 << bit;
                    false
                }
                Damage::Extend(k) => {
                    bytes.extend(std::iter::repeat_n(0x42, k as usize));
                    false
                }
                Damage::Empty => {
                    bytes.clear();
                    false
                }
                Damage::Random(seed, n) => {
                    bytes = Rng(seed | 1).bytes(n as usize);
                    false
                }
                Damage::WrongSize(_) => unreachable!("refused above"),
            };
            let mut slot = self.slots[into];
            let old = slot;
            let saved = self.live.get(state as usize);
            let before = self.fmu.log.len();
            let s = self.fmu.deserialize(&bytes, &mut slot);
            self.check(
                "fmi2DeSerializeFMUstate",
                before,
                s,
                if good { OK } else { ERR },
                &damage,
            );
            if s == FMI2_OK {
                self.made(old, slot, saved);
                self.slots[into] = slot;
            } else {
                assert_eq!(slot, old, "a refused deserialization leaves the slot alone");
            }
        }

        /// The end of every sequence: fmi2Reset brings the instance back, it runs, and every
        /// state is freed (the instance is freed on drop).
        fn finish(mut self) -> usize {
            self.reset(3);
            self.initialize("after reset");
            let before = self.fmu.log.len();
            let s = self.fmu.step(0.0, 0.01);
            self.check("fmi2DoStep", before, s, OK, &"after reset");
            let live = self.live.keys();
            for address in live {
                let mut slot = address as fmi2FMUstate;
                let before = self.fmu.log.len();
                let s = self.fmu.free_state(&mut slot);
                self.check("fmi2FreeFMUstate", before, s, OK, &"at the end");
                assert!(slot.is_null());
                self.live.remove(&address);
            }
            self.calls + 1 // and fmi2FreeInstance on drop
        }
    }

    /// The seed of the run: fixed, so that a run is reproducible; HOSTILE_SEED=<number> picks
    /// another, HOSTILE_SEED=random one from the clock (printed, to reproduce a failure).
    fn seed() -> u64 {
        match std::env::var("HOSTILE_SEED") {
            Ok(s) if s == "random" => std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(1, |d| d.as_nanos() as u64),
            Ok(s) => s.parse().expect("HOSTILE_SEED: a number or \"random\""),
            Err(_) => 0x4057_11e5_eed5,
        }
    }

    #[test]
    fn random_call_sequences() {
        let seed = seed();
        let mut bytes = [0u8; 32];
        let mut rng = Rng(seed | 1);
        for chunk in bytes.chunks_mut(8) {
            chunk.copy_from_slice(&rng.next().to_le_bytes());
        }
        let cases = std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(200);
        let config = Config {
            cases,
            failure_persistence: None,
            ..Config::default()
        };
        let mut runner =
            TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &bytes));
        let started = std::time::Instant::now();
        let result = runner.run(
            &(
                3i32..=12,
                prop::sample::select(&[0u8, 1, 2, 2, 2][..]),
                prop::collection::vec(op(), 1..=30),
            ),
            |(segments, stage, ops)| {
                let log = Log::default();
                let mut h = Harness::new(&log, segments, stage);
                for op in &ops {
                    h.run(op);
                }
                let calls = h.finish();
                log.sane();
                SEQUENCES.fetch_add(1, Ordering::Relaxed);
                CALLS.fetch_add(calls, Ordering::Relaxed);
                Ok(())
            },
        );
        if let Err(e) = result {
            panic!("HOSTILE_SEED={seed}: {e}");
        }
        let statuses: Vec<usize> = STATUSES.iter().map(|c| c.load(Ordering::Relaxed)).collect();
        eprintln!(
            "hostile: {} random sequences, {} FMI calls (by status OK/Warning/Discard/Error/Fatal: {:?}), {} steps done, in {:.1} s (HOSTILE_SEED={seed})",
            SEQUENCES.load(Ordering::Relaxed),
            CALLS.load(Ordering::Relaxed),
            &statuses[..5],
            STEPS_DONE.load(Ordering::Relaxed),
            started.elapsed().as_secs_f64()
        );
    }
}

/// True if `x` lies in the range the variable table (and so modelDescription.xml) declares.
fn declared(v: Vr, x: f64) -> bool {
    let info = v.info();
    x.is_finite()
        && x >= info.min.unwrap_or(f64::NEG_INFINITY)
        && x <= info.max.unwrap_or(f64::INFINITY)
}

#[test]
fn huge_finite_inputs_are_refused_by_range_or_stepped() {
    let inputs = [
        Vr::AirshipX,
        Vr::AirshipZ,
        Vr::AirshipVx,
        Vr::AirshipVz,
        Vr::AirshipAy,
        Vr::WindVx,
        Vr::WindVz,
        Vr::WinchRate,
    ];
    let mut seen = [0usize; 5];
    for v in inputs {
        let name = v.info().name;
        let mut values = vec![1e300, -1e300, 1e150, 1e20, -3000.0, f64::MIN_POSITIVE];
        values.extend(v.info().min);
        values.extend(v.info().max);
        for x in values {
            let log = Log::default();
            let fmu = at_stage(&log, Stage::StepComplete);
            assert_eq!(fmu.set_integer(&[(Vr::SolverMaxSteps, 2000)]), FMI2_OK);
            let kept = fmu.real(v);
            let before = log.len();
            let s = fmu.set_real(&[(v, x)]);
            if !declared(v, x) {
                // Outside the declared range: refused like a parameter, the old value kept.
                check_refusal(&fmu, before, s, "fmi2SetReal", &[name, "range"]);
                assert_eq!(fmu.real(v), kept, "{name} kept");
                assert_error_state_then_reset(&fmu);
                continue;
            }
            assert_eq!(s, FMI2_OK, "{name} = {x}; log:\n{}", log.dump());
            let mut t = 0.0;
            for _ in 0..3 {
                let before = log.len();
                let s = fmu.step(t, 0.5);
                assert!((0..=3).contains(&s), "{name} = {x}: status {s}");
                seen[s as usize] += 1;
                if s == FMI2_OK || s == FMI2_WARNING {
                    let out = fmu.reals(&OUTPUTS);
                    assert!(
                        out.iter().all(|y| y.is_finite()),
                        "{name} = {x}: fmi2DoStep returned {s} with outputs {out:?}; log:\n{}",
                        log.dump()
                    );
                    t += 0.5;
                } else {
                    log.expect(before, s, &["fmi2DoStep"]);
                    break;
                }
            }
            log.sane();
            assert_eq!(fmu.reset(), FMI2_OK);
        }
    }
    eprintln!(
        "huge inputs: step statuses OK/Warning/Discard/Error {:?}",
        &seen[..4]
    );
}

/// Takes an FMU state, serializes it and reads it back: the FMU must accept every state it
/// handed out itself. Returns the status of the deserialization.
fn round_trip(fmu: &Fmu) -> fmi2Status {
    let mut state = some_state(fmu);
    let bytes = fmu.serialize(state);
    let mut copy: fmi2FMUstate = std::ptr::null_mut();
    let s = fmu.deserialize(&bytes, &mut copy);
    if s == FMI2_OK {
        assert_eq!(
            fmu.serialize(copy),
            bytes,
            "the copy serializes to the same bytes"
        );
        assert_eq!(fmu.free_state(&mut copy), FMI2_OK);
    }
    assert_eq!(fmu.free_state(&mut state), FMI2_OK);
    s
}

#[test]
fn states_round_trip_after_a_discard_and_after_errors() {
    // A step that cannot finish (budget of one internal step): fmi2Discard, StepFailed.
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    assert_eq!(fmu.set_integer(&[(Vr::SolverMaxSteps, 1)]), FMI2_OK);
    assert_eq!(fmu.set_real(&[(Vr::WindVx, 30.0)]), FMI2_OK);
    let before = log.len();
    assert_eq!(fmu.step(0.0, 0.5), FMI2_DISCARD, "log:\n{}", log.dump());
    log.expect(before, FMI2_DISCARD, &["fmi2DoStep", "step failed"]);
    assert_eq!(round_trip(&fmu), FMI2_OK, "log:\n{}", log.dump());
    // The largest inputs allowed, which make the step fail.
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    let largest = |v: Vr| v.info().max.unwrap_or(1e308);
    assert_eq!(
        fmu.set_real(&[
            (Vr::AirshipVx, largest(Vr::AirshipVx)),
            (Vr::AirshipAx, largest(Vr::AirshipAx))
        ]),
        FMI2_OK
    );
    let s = fmu.step(0.0, 0.5);
    assert!((0..=2).contains(&s), "status {s}");
    assert_eq!(round_trip(&fmu), FMI2_OK, "log:\n{}", log.dump());
    // In the Error state.
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    assert_eq!(fmu.step(5.0, 0.1), FMI2_ERROR);
    assert_eq!(round_trip(&fmu), FMI2_OK, "log:\n{}", log.dump());
    log.sane();
}

/// Sets parameters that are each in range but not consistent together (the FMU checks the
/// combination only when it builds the simulation), takes an FMU state and round-trips it.
#[track_caller]
fn inconsistent_round_trip(stage: Stage, reals: &[(Vr, f64)]) {
    let log = Log::default();
    let fmu = at_stage(&log, stage);
    assert_eq!(fmu.set_real(reals), FMI2_OK, "{reals:?} are each in range");
    let before = log.len();
    let s = round_trip(&fmu);
    assert_eq!(
        s,
        FMI2_OK,
        "a state the FMU made itself ({reals:?}) must deserialize; log:\n{}",
        Log::dump_since(&log, before)
    );
}

/// Regression: fmi2DeSerializeFMUstate refused such states (Parameters::decode ran the
/// consistency check that fmi2SetReal before initialization does not).
#[test]
fn states_with_inconsistent_parameters_round_trip() {
    // winch.max_length below tether.length.
    inconsistent_round_trip(Stage::Instantiated, &[(Vr::WinchMaxLength, 1.0)]);
    // winch.min_length above tether.length.
    inconsistent_round_trip(Stage::Initialization, &[(Vr::WinchMinLength, 3000.0)]);
    // Massless inner nodes.
    inconsistent_round_trip(Stage::Initialization, &[(Vr::TetherLinearDensity, 0.0)]);
    // tether.length below winch.min_length.
    inconsistent_round_trip(Stage::Instantiated, &[(Vr::TetherLength, 0.5)]);
}

/// Regression: the ISA density was NaN above about 183 km (the extrapolated top layer reached
/// 0 K), so initialization there failed with a misleading message ("the net load below link 10
/// is zero"), and an airship moved there later got NaN forces with fmi2OK.
#[test]
fn isa_above_86_km_stays_finite() {
    // The module documents the continuation above 86 km as "positive and monotone".
    for z in [150e3, 184e3, 250e3, 1e6] {
        let rho = tether::physics::atmosphere::isa_density(z);
        assert!(rho.is_finite() && rho >= 0.0, "isa_density({z}) = {rho}");
    }
    // Initialized there: the tether hangs in near vacuum.
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Instantiated);
    assert_eq!(fmu.set_real(&[(Vr::AirshipZ, 250e3)]), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.exit_init(), FMI2_OK, "log:\n{}", log.dump());
    // Moved there after initialization: fmi2GetReal says fmi2OK, so the values must be finite.
    let log = Log::default();
    let fmu = at_stage(&log, Stage::StepComplete);
    assert_eq!(fmu.set_real(&[(Vr::AirshipZ, 250e3)]), FMI2_OK);
    let out = fmu.reals(&OUTPUTS);
    assert!(
        out.iter().all(|x| x.is_finite()),
        "fmi2OK with outputs {out:?}"
    );
}

/// Regression: airship.z = 1e20 m (finite, beyond the float resolution of the link length)
/// was accepted with fmi2OK and turned the chain state into NaN; after the failed step its FMU
/// state could not be deserialized ("state vector of 60 numbers does not fit 10 links", really
/// a non-finite value).
#[test]
fn absurd_altitudes_are_refused_or_stay_finite() {
    let log = Log::default();
    let fmu = at_stage(&log, Stage::Instantiated);
    // Constant density, so that the ISA (see isa_above_86_km_stays_finite) plays no part.
    assert_eq!(fmu.set_integer(&[(Vr::EnvAtmosphere, 1)]), FMI2_OK);
    assert_eq!(fmu.set_real(&[(Vr::AirshipZ, 3000.0)]), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.exit_init(), FMI2_OK);
    let before = log.len();
    let s = fmu.set_real(&[(Vr::AirshipZ, 1e20)]);
    if s == FMI2_ERROR {
        // Refusing it is fine, with a message naming the input.
        log.expect(before, FMI2_ERROR, &["fmi2SetReal", "airship.z"]);
        return;
    }
    assert_eq!(s, FMI2_OK);
    let out = fmu.reals(&OUTPUTS);
    let bad: Vec<_> = OUTPUTS
        .iter()
        .zip(&out)
        .filter(|(_, x)| !x.is_finite())
        .collect();
    let s = fmu.step(0.0, 0.1);
    let trip = round_trip(&fmu);
    assert!(
        bad.is_empty() && trip == FMI2_OK,
        "non-finite outputs with fmi2OK: {bad:?}; step status {s}; round trip status {trip}; \
         log:\n{}",
        log.dump()
    );
}

/// Issue 10: a state deserialized into an instance set up with other parameters takes the
/// state's parameters consistently (segments, body mass and all), and then steps exactly as
/// the instance it came from.
#[test]
fn issue_10_a_state_brings_its_parameters_into_another_instance() {
    let other_log = Log::default();
    let (other, bytes) = stepped_with_bytes(&other_log);
    let log = Log::default();
    let fmu = Fmu::new(&log, "other parameters");
    assert_eq!(
        fmu.set_integer(&[(Vr::TetherSegments, 37)]),
        FMI2_OK,
        "{}",
        log.dump()
    );
    assert_eq!(fmu.set_real(&[(Vr::BodyMass, 2.5)]), FMI2_OK);
    assert_eq!(fmu.setup(0.0), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    assert_eq!(fmu.exit_init(), FMI2_OK, "{}", log.dump());
    let mut slot: fmi2FMUstate = std::ptr::null_mut();
    assert_eq!(
        fmu.deserialize(&bytes, &mut slot),
        FMI2_OK,
        "{}",
        log.dump()
    );
    assert_eq!(fmu.set_state(slot), FMI2_OK);
    assert_eq!(fmu.integer(Vr::TetherSegments), 10);
    assert_eq!(fmu.real(Vr::BodyMass), other.real(Vr::BodyMass));
    assert_eq!(fmu.step(0.1, 0.1), FMI2_OK, "{}", log.dump());
    assert_eq!(other.step(0.1, 0.1), FMI2_OK);
    assert_eq!(bits(&fmu.reals(&OUTPUTS)), bits(&other.reals(&OUTPUTS)));
    assert_eq!(fmu.free_state(&mut slot), FMI2_OK);
    log.sane();
    other_log.sane();
}

/// Issue 10, class 2 at the C boundary: a chain outside the validated envelope is refused at
/// fmi2ExitInitializationMode with fmi2Error and a log line naming the quantity and the limit.
#[test]
fn issue_10_outside_the_envelope_exit_initialization_is_refused_by_name() {
    let log = Log::default();
    let fmu = Fmu::new(&log, "envelope");
    assert_eq!(fmu.set_integer(&[(Vr::TetherSegments, 1000)]), FMI2_OK);
    assert_eq!(
        fmu.set_real(&[(Vr::BodyMass, 1e5), (Vr::TetherLinearDensity, 1e-7)]),
        FMI2_OK
    );
    assert_eq!(fmu.setup(0.0), FMI2_OK);
    assert_eq!(fmu.enter_init(), FMI2_OK);
    let before = log.len();
    assert_eq!(fmu.exit_init(), FMI2_ERROR);
    log.expect(
        before,
        FMI2_ERROR,
        &[
            "fmi2ExitInitializationMode",
            "body.mass / node mass",
            "limit 1e8",
        ],
    );
}
