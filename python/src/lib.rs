//! `psoc._psoc`, the compiled half of the Python package `psoc` (docs/python.md).
//!
//! A client of the library, outside its rooms: every value here is what a library function
//! gives — hardware models (`hw`), mask sources (`mask::open`), their ledger
//! (`mask::source::cost_json`), EPP (`epp::synthetic`, `epp::gamma`), the battery
//! (`quality`) — and this file only converts arguments and results. Numbers a user gives are
//! checked with the library's own bounds before anything is allocated; bad input raises
//! `ValueError` with the library's message (file, field, value, range), an internal failure
//! `RuntimeError`. The GIL is released while bits are drawn, analysed or simulated.

use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods, PyUntypedArray,
    PyUntypedArrayMethods, dtype,
};
use psoc::hw::HwModel;
use psoc::hw::KeepP;
use psoc::mask::open::{self, OpenSpec, SourceSpec};
use psoc::mask::source::{self as msrc, MaskBits, MaskSource};
use psoc::{Error, ErrorKind};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use std::mem::MaybeUninit;
use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard};

/// The library's error as a Python exception: bad input (and an architecture that cannot
/// serve a probability) is `ValueError`, anything else `RuntimeError`; the message is the
/// library's, unchanged.
fn py_err(e: Error) -> PyErr {
    let e = e.rename_field(py_arg_of);
    match e.kind {
        ErrorKind::BadInput | ErrorKind::Unservable => PyValueError::new_err(e.message),
        ErrorKind::Internal | ErrorKind::TestFailed => PyRuntimeError::new_err(e.message),
    }
}

/// The argument of this module's functions that sets the library's field `field`, where the
/// two names differ (the library names fields; a Python user reads the argument they passed).
fn py_arg_of(field: &str) -> Option<String> {
    let arg = match field {
        "masks" => "spec",
        // The other fields are named as the arguments are (keep, seed, lanes, precision_bits, …).
        _ => return None,
    };
    Some(format!("argument `{arg}`"))
}

/// A JSON value as the Python object `json.loads` makes of it (dicts, lists, floats, …).
fn to_py<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| PyRuntimeError::new_err(format!("serialising a result to JSON: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// A whole number a user gave, checked into `[0, max]` with the library's range message.
fn count(field: &str, v: i128, max: u64) -> PyResult<u64> {
    if v < 0 || v > i128::from(max) {
        return Err(py_err(Error::out_of_range(field, v, &format!("[0, {max}]"))));
    }
    Ok(v as u64)
}

/// A seed: any whole number in [0, 2^64 − 1].
fn seed_of(v: i128) -> PyResult<u64> {
    count("seed", v, u64::MAX)
}

/// An optional lane count in [1, `hw::MAX_LANES`].
fn lanes_of(v: Option<i128>) -> PyResult<Option<u32>> {
    v.map(|l| {
        if !(1..=i128::from(psoc::hw::MAX_LANES)).contains(&l) {
            return Err(py_err(Error::out_of_range(
                "lanes",
                l,
                &format!("[1, {}]", psoc::hw::MAX_LANES),
            )));
        }
        Ok(l as u32)
    })
    .transpose()
}

// ───────────────────────────── hardware models ─────────────────────────────

/// A `psoc-hw/1` architecture (docs/hw-models.md), loaded and validated by the library.
#[pyclass(name = "HwModel", module = "psoc._psoc", frozen)]
struct PyHwModel {
    model: HwModel,
    origin: String,
}

#[pymethods]
impl PyHwModel {
    /// Load and validate the parameter file at `path` (what `psoc hw validate` checks).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let model = HwModel::load(&path).map_err(py_err)?;
        Ok(PyHwModel {
            model,
            origin: path.display().to_string(),
        })
    }

    /// Parse and validate a model from JSON text; `origin` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "<string>"))]
    fn from_json(text: &str, origin: &str) -> PyResult<Self> {
        let model = HwModel::from_json_str(text, origin).map_err(py_err)?;
        Ok(PyHwModel {
            model,
            origin: origin.to_string(),
        })
    }

    /// The embedded default architecture (hw-models/pcmos-sa1100.json).
    #[staticmethod]
    fn default() -> Self {
        PyHwModel {
            model: HwModel::default_model(),
            origin: psoc::hw::DEFAULT_MODEL_NAME.to_string(),
        }
    }

    /// The architecture's name (the file's `name`).
    #[getter]
    fn name(&self) -> &str {
        &self.model.name
    }

    /// Where the model came from (a path, `<string>` or the embedded default).
    #[getter]
    fn origin(&self) -> &str {
        &self.origin
    }

    /// The mask generator's kind: `pcmos`, `lfsr` or `software`.
    #[getter]
    fn kind(&self) -> String {
        format!("{:?}", self.model.mask_generator.kind()).to_lowercase()
    }

    /// Lanes of the coprocessor (mask bits per coprocessor cycle); `None` for software.
    #[getter]
    fn lanes(&self) -> Option<u32> {
        self.model.mask_generator.coproc().map(|c| c.lanes)
    }

    /// Host clock, Hz.
    #[getter]
    fn host_clock_hz(&self) -> f64 {
        self.model.host.clock_hz
    }

    /// Re-run the library's validation (raises `ValueError` naming the field).
    fn validate(&self) -> PyResult<()> {
        self.model.validate().map_err(|e| py_err(e.context(&self.origin)))
    }

    /// The resolved view `psoc hw show --json` prints (derived σ, Vdd or p, energy per mask
    /// bit by ledger entry, bits/s, lane p_i; SI units, the unit in every key), at keep
    /// probability `keep` (default: the file's own operating point).
    #[pyo3(signature = (keep = None))]
    fn show<'py>(&self, py: Python<'py>, keep: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
        let r = psoc::chip::resolved::resolve(&self.model, keep)
            .map_err(|e| py_err(e.context(self.origin.as_str())))?;
        to_py(py, &r)
    }

    fn __repr__(&self) -> String {
        format!(
            "HwModel(name={:?}, kind={:?}, origin={:?})",
            self.model.name,
            self.kind(),
            self.origin
        )
    }
}

/// Validate the hardware file at `path` as `psoc hw validate` does: returns the model's name,
/// or raises `ValueError` with the message that command prints (file, field, value, range).
#[pyfunction]
fn validate_hw(path: PathBuf) -> PyResult<String> {
    HwModel::load(&path).map(|m| m.name).map_err(py_err)
}

/// A model given as an `HwModel` or a path to its file.
fn model_of(hw: &Bound<'_, PyAny>) -> PyResult<HwModel> {
    if let Ok(m) = hw.cast::<PyHwModel>() {
        return Ok(m.get().model.clone());
    }
    let path: PathBuf = hw.extract().map_err(|_| {
        PyValueError::new_err(format!(
            "hw: expected an HwModel or a path to a psoc-hw/1 file, got {}",
            type_name(hw)
        ))
    })?;
    HwModel::load(&path).map_err(py_err)
}

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

// ───────────────────────────── mask sources ─────────────────────────────

/// The library's description of a source and its options (`mask::open::OpenSpec`) from the
/// arguments the command line's source flags also take.
fn spec_of(
    spec: &str,
    keep: Option<f64>,
    seed: i128,
    lanes: Option<i128>,
    precision_bits: i128,
    wrap: bool,
) -> PyResult<OpenSpec> {
    let source = spec.parse::<SourceSpec>().and_then(|s| s.with_wrap(wrap)).map_err(py_err)?;
    let mut s = OpenSpec::new(source);
    s.keep = keep.map(KeepP::new).transpose().map_err(py_err)?;
    s.seed = seed_of(seed)?;
    s.lanes = lanes_of(lanes)?;
    s.precision_bits = count("precision_bits", precision_bits, u64::from(u32::MAX))? as u32;
    Ok(s)
}

struct State {
    source: Box<dyn MaskSource>,
    /// Bits handed out through this object so far.
    drawn: u64,
}

/// A mask source opened by the library from a description (`mask::open::open_source`).
#[pyclass(name = "MaskSource", module = "psoc._psoc", frozen)]
struct PyMaskSource {
    state: Mutex<State>,
    spec: String,
    keep_p: f64,
    lanes: u32,
    seed: u64,
    header: serde_json::Value,
}

impl PyMaskSource {
    fn lock(&self) -> PyResult<MutexGuard<'_, State>> {
        self.state
            .lock()
            .map_err(|_| PyRuntimeError::new_err("mask source: an earlier call failed while drawing bits"))
    }

    /// Draw `n` bits from the source with `draw`, without the GIL, and count them.
    fn draw(
        &self,
        py: Python<'_>,
        n: usize,
        draw: impl FnOnce(&mut dyn MaskSource) -> psoc::Result<()> + Send,
    ) -> PyResult<()> {
        py.detach(|| -> PyResult<()> {
            let mut st = self.lock()?;
            draw(st.source.as_mut()).map_err(py_err)?;
            st.drawn += n as u64;
            Ok(())
        })
    }
}

#[pymethods]
impl PyMaskSource {
    /// Open the source `spec` names: `ideal`, `hw:FILE` (that architecture's coprocessor) or
    /// `trace:FILE` (a recorded `.psmask` trace), as `psoc masks record` opens `--ideal`,
    /// `--hw FILE` or `--replay FILE` with the same `--keep`, `--seed`, `--lanes`,
    /// `--precision-bits` and `--wrap`.
    #[new]
    #[pyo3(signature = (spec, keep = None, seed = 1, lanes = None, precision_bits = 16, wrap = false))]
    fn new(
        spec: &str,
        keep: Option<f64>,
        seed: i128,
        lanes: Option<i128>,
        precision_bits: i128,
        wrap: bool,
    ) -> PyResult<Self> {
        let s = spec_of(spec, keep, seed, lanes, precision_bits, wrap)?;
        let o = open::open_source(&s).map_err(py_err)?;
        let h = &o.header;
        let header = serde_json::json!({
            "arch_name": h.arch_name,
            "arch_hash": h.arch_hash.iter().map(|b| format!("{b:02x}")).collect::<String>(),
            "keep_p": h.keep_p,
            "seed": h.seed,
            "lanes": h.lanes,
            "params": serde_json::from_str::<serde_json::Value>(&h.params_json).unwrap_or_default(),
        });
        Ok(PyMaskSource {
            keep_p: o.source.keep_p(),
            lanes: o.lanes,
            seed: s.seed,
            spec: spec.to_string(),
            header,
            state: Mutex::new(State {
                source: o.source,
                drawn: 0,
            }),
        })
    }

    /// The keep probability the bits are made at, after the source's quantisation.
    #[getter]
    fn keep_p(&self) -> f64 {
        self.keep_p
    }

    /// Lanes the stream is laid out in (bit t·L + i = lane i at cycle t).
    #[getter]
    fn lanes(&self) -> u32 {
        self.lanes
    }

    /// The seed of the bits.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    /// The description the source was opened from.
    #[getter]
    fn spec(&self) -> &str {
        &self.spec
    }

    /// What a trace of this source's bits would say in its header (architecture, hash, keep
    /// p, seed, lanes, creation parameters).
    #[getter]
    fn header<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.header)
    }

    /// Bits handed out by this object so far.
    #[getter]
    fn bits_drawn(&self) -> PyResult<u64> {
        Ok(self.lock()?.drawn)
    }

    /// The next `n × units` bits as a C-ordered `bool` array of shape (n, units): row s holds
    /// bits s·units … (s+1)·units − 1 of the stream (the library's batch layout). True = keep.
    fn fill<'py>(&self, py: Python<'py>, n: i128, units: i128) -> PyResult<Bound<'py, PyAny>> {
        let n = count("n", n, msrc::MAX_FILL_BITS)?;
        let units = count("units", units, msrc::MAX_FILL_BITS)?;
        let len = msrc::check_fill(n, units, "fill").map_err(py_err)?;
        // A fresh array, not zeroed first: every byte is about to be overwritten, and zeroing
        // 256 KiB costs about as much as spreading the bits at keep ½.
        // SAFETY: the array's elements are all written below before Python sees it.
        let arr = unsafe { PyArray2::<bool>::new(py, [n as usize, units as usize], false) };
        // SAFETY: the array is new, C-contiguous and held only here, so its `len` bytes are
        // this slice's alone; `fill_bytes_uninit` writes only 0 and 1, valid bools.
        let out = unsafe { bool_bytes(arr.data(), len) };
        self.draw(py, len, |src| msrc::fill_bytes_uninit(src, out))?;
        Ok(arr.into_any())
    }

    /// Overwrite every element of `out` (a writeable, C-contiguous `bool` array of any shape)
    /// with the next bits of the stream, in C order; no allocation.
    fn fill_into(&self, py: Python<'_>, out: &Bound<'_, PyAny>) -> PyResult<()> {
        let arr = bool_array(py, out, "out")?;
        if !arr.is_c_contiguous() {
            return Err(PyValueError::new_err("out: the array must be C-contiguous"));
        }
        let len = msrc::check_fill(arr.len() as u64, 1, "fill_into").map_err(py_err)?;
        let mut rw = arr
            .try_readwrite()
            .map_err(|e| PyValueError::new_err(format!("out: the array is not writeable: {e}")))?;
        let slice = rw
            .as_slice_mut()
            .map_err(|e| PyValueError::new_err(format!("out: {e}")))?;
        // SAFETY: `slice` is the array's `len` bools, borrowed mutably for this call; the fill
        // writes only 0 and 1, valid bools.
        let out = unsafe { bool_bytes(slice.as_mut_ptr(), len) };
        self.draw(py, len, |src| msrc::fill_bytes_uninit(src, out))
    }

    /// The next `n_bits` bits packed into ⌈n_bits / 64⌉ `uint64` words, LSB first (bit k is
    /// bit k mod 64 of word k / 64, the layout of a trace's payload); pad bits are 0.
    fn fill_words<'py>(&self, py: Python<'py>, n_bits: i128) -> PyResult<Bound<'py, PyArray1<u64>>> {
        let n = count("n_bits", n_bits, msrc::MAX_FILL_BITS)? as usize;
        let mut words = vec![0u64; n.div_ceil(64)];
        self.draw(py, n, |src| {
            src.fill(&mut MaskBits::from_slice_mut(&mut words)[..n])
        })?;
        Ok(PyArray1::from_vec(py, words))
    }

    /// The host has spent `cycles` deterministic host cycles (e.g. a forward pass) since its
    /// last request. A hardware source advances its coprocessor (which refills its FIFO) and
    /// charges the cycles to its ledger, returning True; other sources ignore them (False).
    fn host_compute(&self, py: Python<'_>, cycles: i128) -> PyResult<bool> {
        let c = count("cycles", cycles, 1 << 40)?;
        py.detach(|| self.lock()?.source.host_compute(c).map_err(py_err))
    }

    /// What the bits drawn so far cost, SI units: energy (J), time (s), EPP (J·s), host
    /// cycles, the mask bits' share (`mask_energy_j`, `mask_time_s`), every ledger event's
    /// count and energy under `entries`, and the supply's counters (bits delivered, stalls,
    /// FIFO) under `supply`. `None` for a source that models no hardware.
    fn ledger<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let v = msrc::cost_json(self.lock()?.source.as_ref());
        v.map(|v| to_py(py, &v)).transpose()
    }

    /// Energy the bits drawn so far cost, J (the ledger's mask share); `None` for a source
    /// that models no hardware. Cheap: for logging every step.
    #[getter]
    fn mask_energy_j(&self) -> PyResult<Option<f64>> {
        Ok(self.lock()?.source.ledger().map(|l| l.mask_energy_j()))
    }

    /// Elapsed time of the source's host, s; `None` for a source that models no hardware.
    #[getter]
    fn time_s(&self) -> PyResult<Option<f64>> {
        Ok(self.lock()?.source.ledger().map(|l| l.time_s()))
    }

    fn __repr__(&self) -> String {
        format!(
            "MaskSource({:?}, keep_p={}, seed={}, lanes={})",
            self.spec, self.keep_p, self.seed, self.lanes
        )
    }
}

/// The `len` bools at `data` as bytes that are only ever written.
///
/// # Safety
/// `data` must point to `len` bools that nothing else reads or writes while the slice lives,
/// and only 0 or 1 may be written through it.
unsafe fn bool_bytes<'a>(data: *mut bool, len: usize) -> &'a mut [MaybeUninit<u8>] {
    if len == 0 {
        return &mut [];
    }
    // SAFETY: as the caller promises; a bool has u8's size and alignment.
    unsafe { std::slice::from_raw_parts_mut(data.cast::<MaybeUninit<u8>>(), len) }
}

/// `obj` as a NumPy `bool` array, or `ValueError` naming `what`, the type and the dtype.
fn bool_array<'py>(
    py: Python<'py>,
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<Bound<'py, PyArrayDyn<bool>>> {
    let arr = obj.cast::<PyUntypedArray>().map_err(|_| {
        PyValueError::new_err(format!("{what}: expected a numpy array, got {}", type_name(obj)))
    })?;
    if !arr.dtype().is_equiv_to(&dtype::<bool>(py)) {
        return Err(PyValueError::new_err(format!(
            "{what}: dtype must be bool, got {}",
            arr.dtype()
        )));
    }
    Ok(arr.cast::<PyArrayDyn<bool>>()?.clone())
}

/// Record `bits` bits of the source `spec` names into the trace `path`, exactly as `psoc masks
/// record` does with the same arguments; returns the trace's header and, for hardware, what
/// the bits cost (`ledger`).
#[pyfunction]
#[pyo3(signature = (spec, path, bits, keep = None, seed = 1, lanes = None, precision_bits = 16, wrap = false))]
#[allow(clippy::too_many_arguments)]
fn record<'py>(
    py: Python<'py>,
    spec: &str,
    path: PathBuf,
    bits: i128,
    keep: Option<f64>,
    seed: i128,
    lanes: Option<i128>,
    precision_bits: i128,
    wrap: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let s = spec_of(spec, keep, seed, lanes, precision_bits, wrap)?;
    let bits = count("bits", bits, psoc::mask::trace::MAX_BITS)?;
    let o = py.detach(|| open::record(&s, bits, &path)).map_err(py_err)?;
    let v = serde_json::json!({
        "path": path.display().to_string(),
        "arch_name": o.header.arch_name,
        "keep_p": o.header.keep_p,
        "seed": o.header.seed,
        "lanes": o.header.lanes,
        "bit_count": o.header.bit_count,
        "ledger": msrc::cost_json(o.source.as_ref()),
    });
    to_py(py, &v)
}

// ───────────────────────────── EPP ─────────────────────────────

/// The synthetic EPP workload (docs/epp.md) on architecture `hw` and on its software baseline:
/// `requests` × (`host_cycles` deterministic host cycles, then a request for `bits` mask
/// bits). Returns Γ by eq. 4 (measured from both ledgers) and eq. 5 (predicted), the eq. 5
/// terms, both ledgers and the supply counters, SI units — `epp::synthetic::evaluate`.
#[pyfunction]
#[pyo3(signature = (hw, requests = 1000, bits = 32, host_cycles = 2000, keep = None, seed = 1))]
fn epp_synthetic<'py>(
    py: Python<'py>,
    hw: &Bound<'py, PyAny>,
    requests: i128,
    bits: i128,
    host_cycles: i128,
    keep: Option<f64>,
    seed: i128,
) -> PyResult<Bound<'py, PyAny>> {
    use psoc::epp::synthetic::{MAX_BITS, MAX_HOST_CYCLES, MAX_REQUESTS, Workload};
    let model = model_of(hw)?;
    let w = Workload {
        requests: count("requests", requests, MAX_REQUESTS)?,
        bits_per_request: count("bits", bits, MAX_BITS)?,
        host_cycles_per_request: count("host_cycles", host_cycles, MAX_HOST_CYCLES)?,
    };
    let seed = seed_of(seed)?;
    let keep = keep.map(KeepP::new).transpose().map_err(py_err)?;
    let r = py
        .detach(|| psoc::epp::evaluate(&model, &w, keep, seed))
        .map_err(py_err)?;
    to_py(py, &r)
}

/// Γ predicted by eq. 5 for the host of `hw` at flux `flux` (mask bits per deterministic host
/// cycle), with its terms (J, s): `{"gamma_eq5": Γ or None, "terms": {...}}`.
#[pyfunction]
fn gamma_eq5<'py>(py: Python<'py>, hw: &Bound<'py, PyAny>, flux: f64) -> PyResult<Bound<'py, PyAny>> {
    if !(flux.is_finite() && flux >= 0.0) {
        return Err(py_err(Error::out_of_range(
            "flux",
            flux,
            "[0, ∞) bits per host cycle",
        )));
    }
    let model = model_of(hw)?;
    let (g, terms) = psoc::epp::predicted_gamma(&model.host, flux);
    to_py(py, &serde_json::json!({ "gamma_eq5": g, "terms": terms }))
}

// ───────────────────────────── the battery ─────────────────────────────

/// The statistical battery (docs/quality.md) on a stream given as a NumPy array: `bool` (any
/// shape, read in C order; `n_bits` defaults to its size) or `uint64` words (LSB first;
/// `n_bits` defaults to 64 per word), from `lanes` lanes (bit t·L + i = lane i at cycle t),
/// against keep probability `keep`, family-wise at `alpha`. Returns the report `psoc masks
/// analyze --json` prints.
#[pyfunction]
#[pyo3(signature = (bits, keep, lanes = 1, alpha = 0.01, weak = None, n_bits = None, source = "array"))]
#[allow(clippy::too_many_arguments)]
fn analyze<'py>(
    py: Python<'py>,
    bits: &Bound<'py, PyAny>,
    keep: f64,
    lanes: i128,
    alpha: f64,
    weak: Option<f64>,
    n_bits: Option<i128>,
    source: &str,
) -> PyResult<Bound<'py, PyAny>> {
    let lanes = lanes_of(Some(lanes))?.unwrap_or(1);
    let arr = bits.cast::<PyUntypedArray>().map_err(|_| {
        PyValueError::new_err(format!("bits: expected a numpy array, got {}", type_name(bits)))
    })?;
    let max = psoc::quality::MAX_BITS;
    let (words, have) = if arr.dtype().is_equiv_to(&dtype::<bool>(py)) {
        if !arr.is_c_contiguous() {
            return Err(PyValueError::new_err("bits: the array must be C-contiguous"));
        }
        if arr.len() as u64 > max {
            return Err(py_err(Error::out_of_range(
                "bits",
                arr.len(),
                &format!("[1, 2^31 = {max}] per analysis"),
            )));
        }
        // Read through a uint8 view: a bool array's bytes need not all be 0 or 1.
        let v = arr
            .call_method1("reshape", (-1,))?
            .call_method1("view", (dtype::<u8>(py),))?;
        let a = v
            .cast::<PyArray1<u8>>()
            .map_err(|_| PyRuntimeError::new_err("bits: a bool array's uint8 view is not uint8"))?;
        let ro = a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("bits: {e}")))?;
        let s = ro
            .as_slice()
            .map_err(|_| PyValueError::new_err("bits: the array must be C-contiguous"))?;
        (msrc::pack_bytes(s), s.len() as u64)
    } else if arr.dtype().is_equiv_to(&dtype::<u64>(py)) {
        let a = arr.cast::<PyArrayDyn<u64>>()?;
        if a.ndim() != 1 {
            return Err(PyValueError::new_err(format!(
                "bits: a uint64 array of words must be 1-D, got shape {:?}",
                a.shape()
            )));
        }
        let ro = a
            .try_readonly()
            .map_err(|e| PyValueError::new_err(format!("bits: {e}")))?;
        let s = ro
            .as_slice()
            .map_err(|_| PyValueError::new_err("bits: the array must be C-contiguous"))?;
        if s.len() as u64 > max / 64 {
            return Err(py_err(Error::out_of_range(
                "bits",
                s.len() as u64 * 64,
                &format!("[1, 2^31 = {max}] per analysis"),
            )));
        }
        (s.to_vec(), s.len() as u64 * 64)
    } else {
        return Err(PyValueError::new_err(format!(
            "bits: dtype must be bool (one bit per element) or uint64 (packed words), got {}",
            arr.dtype()
        )));
    };
    let n = match n_bits {
        None => have,
        Some(v) => count("n_bits", v, have)?,
    };
    let level = psoc::quality::Level::new(alpha).map_err(py_err)?;
    let weak = weak.unwrap_or_else(|| psoc::quality::default_weak(alpha));
    let r = py
        .detach(|| psoc::quality::analyze_with(source, &words, n, lanes, keep, level, weak))
        .map_err(py_err)?;
    to_py(py, &r)
}

/// The battery on the trace at `path` (`psoc masks analyze FILE --json`): its bits, lanes and
/// keep p from its header, or against `keep` instead.
#[pyfunction]
#[pyo3(signature = (path, keep = None, alpha = 0.01, weak = None))]
fn analyze_trace<'py>(
    py: Python<'py>,
    path: PathBuf,
    keep: Option<f64>,
    alpha: f64,
    weak: Option<f64>,
) -> PyResult<Bound<'py, PyAny>> {
    let level = psoc::quality::Level::new(alpha).map_err(py_err)?;
    let keep = keep.map(KeepP::new).transpose().map_err(py_err)?;
    let weak = weak.unwrap_or_else(|| psoc::quality::default_weak(alpha));
    let r = py
        .detach(|| psoc::quality::analyze_trace(&path, keep, level, weak))
        .map_err(py_err)?;
    to_py(py, &r)
}

/// The compiled module.
#[pymodule]
fn _psoc(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyHwModel>()?;
    m.add_class::<PyMaskSource>()?;
    m.add_function(wrap_pyfunction!(validate_hw, m)?)?;
    m.add_function(wrap_pyfunction!(record, m)?)?;
    m.add_function(wrap_pyfunction!(epp_synthetic, m)?)?;
    m.add_function(wrap_pyfunction!(gamma_eq5, m)?)?;
    m.add_function(wrap_pyfunction!(analyze, m)?)?;
    m.add_function(wrap_pyfunction!(analyze_trace, m)?)?;
    m.add("MAX_FILL_BITS", msrc::MAX_FILL_BITS)?;
    m.add(
        "__doc__",
        PyString::new(m.py(), "Compiled core of psoc (see the psoc package)."),
    )?;
    Ok(())
}
