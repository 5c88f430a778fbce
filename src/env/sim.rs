//! A small safe layer over mujoco-rs: one MuJoCo model with one `mjData`, and exactly the calls
//! Gymnasium's `MujocoEnv` makes, in the same order (so results are bit-identical to it on the
//! same MuJoCo build).
//!
//! - [`Sim::set_state`] is `mj_resetData`, write `qpos`/`qvel`, `mj_forward` (Gymnasium's reset
//!   followed by `set_state`; `act` is empty for these models).
//! - [`Sim::step`] writes `ctrl`, calls `mj_step` `n` times and then `mj_rnePostConstraint`
//!   (Gymnasium's `do_simulation`), checking MuJoCo's warning counters after every `mj_step`.
//!
//! One `Sim` keeps its `mjData` for its whole life: the constraint solver warm-starts from the
//! previous step's accelerations (`qacc_warmstart`), so recreating the data would change results.
//!
//! MuJoCo's own warnings and errors go to stderr prefixed `mujoco:`, each distinct message once
//! per process; by default MuJoCo would also append them to `MUJOCO_LOG.TXT` in the working
//! directory. Its info and debug messages are dropped.

use std::path::Path;
use std::sync::{Arc, Mutex, Once};

use mujoco_rs::mujoco_c::mjtWarning;
use mujoco_rs::prelude::{MjData, MjLogMessage, MjModel, MjtLogLevel, set_log_handler};

use super::task::SimWarning;
use crate::error::{Error, Result};

/// Names of MuJoCo's warning counters, indexed like `mjData.warning`.
const WARNING_NAMES: [&str; mjtWarning::mjNWARNING as usize] = [
    "mjWARN_INERTIA",
    "mjWARN_CONTACTFULL",
    "mjWARN_CNSTRFULL",
    "mjWARN_BADQPOS",
    "mjWARN_BADQVEL",
    "mjWARN_BADQACC",
    "mjWARN_BADCTRL",
];

/// What each warning means for the simulation, for the message in [`SimWarning`].
const WARNING_MEANINGS: [&str; mjtWarning::mjNWARNING as usize] = [
    "a body has (near-)zero inertia; the dynamics are ill-defined",
    "the contact buffer is full; contacts were dropped",
    "the constraint buffer is full; constraints were dropped",
    "qpos became NaN/Inf or exceeded 1e10; MuJoCo reset the state",
    "qvel became NaN/Inf or exceeded 1e10; MuJoCo reset the state",
    "qacc became NaN/Inf or exceeded 1e10 (simulation unstable); MuJoCo reset the state",
    "ctrl was NaN/Inf or exceeded 1e10; MuJoCo zeroed the controls",
];

static LOG_HANDLER: Once = Once::new();

/// Messages already printed: each distinct one goes to stderr once per process (the
/// half_cheetah.xml deprecation notice would otherwise repeat for every environment built).
static SEEN_MESSAGES: Mutex<Vec<String>> = Mutex::new(Vec::new());

fn mujoco_log_to_stderr(message: &MjLogMessage) {
    // Info and debug messages (e.g. compile timings at every model load) are not for users.
    if !matches!(
        message.level(),
        MjtLogLevel::mjLOG_WARNING | MjtLogLevel::mjLOG_ERROR
    ) {
        return;
    }
    let body = message.body().unwrap_or_default();
    let sep = if body.is_empty() { "" } else { ": " };
    let text = format!("{:?}: {}{sep}{body}", message.level(), message.subject());
    // A poisoned lock only means another thread panicked while printing; keep going.
    let mut seen = SEEN_MESSAGES.lock().unwrap_or_else(|p| p.into_inner());
    if !seen.contains(&text) {
        eprintln!("mujoco: {text}");
        if seen.len() < 256 {
            seen.push(text);
        }
    }
}

/// Route MuJoCo's log messages to stderr, once per process, before any model is loaded.
fn install_log_handler() {
    LOG_HANDLER.call_once(|| {
        // SAFETY: every MuJoCo call of this crate goes through `Sim`, whose constructors run
        // this first; `Once` blocks any other thread until the handler is in place, so no
        // thread uses MuJoCo while it is installed. The handler neither panics (eprintln on a
        // closed stderr is the only risk, accepted) nor calls log_error.
        unsafe { set_log_handler(mujoco_log_to_stderr) };
    });
}

/// One MuJoCo model and its simulation state.
#[derive(Debug)]
pub struct Sim {
    data: MjData<Arc<MjModel>>,
    nq: usize,
    nv: usize,
    nu: usize,
    /// `qpos`/`qvel` of a freshly made `mjData` (Gymnasium's `init_qpos`, `init_qvel`).
    init_qpos: Vec<f64>,
    init_qvel: Vec<f64>,
    ctrl_low: Vec<f64>,
    ctrl_high: Vec<f64>,
    /// Scratch: the state before the current physics substep, restored when it fails.
    good_qpos: Vec<f64>,
    good_qvel: Vec<f64>,
}

impl Sim {
    /// Compile a model from MJCF text; `label` names it in error messages.
    pub fn from_xml_str(label: &str, xml: &str) -> Result<Sim> {
        install_log_handler();
        let model = MjModel::from_xml_string(xml)
            .map_err(|e| Error::bad_input(format!("{label}: MuJoCo cannot load the model: {e}")))?;
        Sim::with_model(model)
    }

    /// Compile a model from an MJCF file.
    pub fn from_xml_file(path: &Path) -> Result<Sim> {
        install_log_handler();
        if !path.is_file() {
            return Err(Error::bad_input(format!(
                "{}: model file does not exist",
                path.display()
            )));
        }
        let model = MjModel::from_xml(path).map_err(|e| {
            Error::bad_input(format!("{}: MuJoCo cannot load the model: {e}", path.display()))
        })?;
        Sim::with_model(model)
    }

    fn with_model(model: MjModel) -> Result<Sim> {
        let ffi = model.ffi();
        let (nq, nv, nu) = (ffi.nq as usize, ffi.nv as usize, ffi.nu as usize);
        let (ctrl_low, ctrl_high) = model.actuator_ctrlrange().iter().map(|r| (r[0], r[1])).unzip();
        let data = MjData::try_new(Arc::new(model))
            .map_err(|e| Error::internal(format!("MuJoCo cannot allocate mjData: {e}")))?;
        let init_qpos = data.qpos().to_vec();
        let init_qvel = data.qvel().to_vec();
        Ok(Sim {
            good_qpos: init_qpos.clone(),
            good_qvel: init_qvel.clone(),
            data,
            nq,
            nv,
            nu,
            init_qpos,
            init_qvel,
            ctrl_low,
            ctrl_high,
        })
    }

    /// Number of generalized coordinates (`nq`).
    pub fn nq(&self) -> usize {
        self.nq
    }

    /// Number of degrees of freedom (`nv`).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Number of actuators (`nu`).
    pub fn nu(&self) -> usize {
        self.nu
    }

    /// Physics timestep in seconds (`opt.timestep`).
    pub fn timestep_s(&self) -> f64 {
        self.data.model().opt().timestep
    }

    /// Simulated time in seconds since the last reset (`mjData.time`).
    pub fn time_s(&self) -> f64 {
        self.data.time()
    }

    /// `qpos` of a fresh `mjData` (the model's `qpos0`).
    pub fn init_qpos(&self) -> &[f64] {
        &self.init_qpos
    }

    /// `qvel` of a fresh `mjData` (zeros).
    pub fn init_qvel(&self) -> &[f64] {
        &self.init_qvel
    }

    /// Lower ends of the actuators' control ranges.
    pub fn ctrl_low(&self) -> &[f64] {
        &self.ctrl_low
    }

    /// Upper ends of the actuators' control ranges.
    pub fn ctrl_high(&self) -> &[f64] {
        &self.ctrl_high
    }

    /// Current generalized positions.
    pub fn qpos(&self) -> &[f64] {
        self.data.qpos()
    }

    /// Current generalized velocities.
    pub fn qvel(&self) -> &[f64] {
        self.data.qvel()
    }

    /// `mj_resetData`, then write `qpos` and `qvel`, then `mj_forward`. The lengths must be
    /// `nq` and `nv` (the caller checks user input; a mismatch here is a bug).
    pub fn set_state(&mut self, qpos: &[f64], qvel: &[f64]) {
        assert!(
            qpos.len() == self.nq && qvel.len() == self.nv,
            "state length mismatch"
        );
        self.data.reset();
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.qvel_mut().copy_from_slice(qvel);
        self.data.forward();
    }

    /// Write `ctrl` (length `nu`, unclamped), advance `nstep` physics steps, then
    /// `mj_rnePostConstraint`: Gymnasium's `do_simulation`.
    ///
    /// If a physics step raises a MuJoCo warning (or resets the state, which MuJoCo does after
    /// a bad qpos/qvel/qacc), stepping stops, the state before that step is restored (positions,
    /// velocities, time, then `mj_forward`), and the warning is returned.
    pub fn step(&mut self, ctrl: &[f64], nstep: usize) -> std::result::Result<(), SimWarning> {
        assert!(ctrl.len() == self.nu, "ctrl length mismatch");
        self.data.ctrl_mut().copy_from_slice(ctrl);
        let mut counts = self.warning_counts();
        for substep in 0..nstep {
            self.good_qpos.copy_from_slice(self.data.qpos());
            self.good_qvel.copy_from_slice(self.data.qvel());
            let time_before = self.data.time();
            self.data.step();
            let after = self.warning_counts();
            // A reset without a warning would show as time going back; treat it alike.
            let raised = (0..after.len()).find(|&w| after[w] > counts[w]);
            if raised.is_some() || self.data.time() <= time_before {
                let warning = match raised {
                    Some(w) => SimWarning {
                        kind: WARNING_NAMES[w],
                        substep,
                        message: WARNING_MEANINGS[w].to_string(),
                    },
                    None => SimWarning {
                        kind: "silent_reset",
                        substep,
                        message: "simulated time went backwards: MuJoCo reset the state".to_string(),
                    },
                };
                self.restore(time_before);
                return Err(warning);
            }
            counts = after;
        }
        self.data.rne_post_constraint();
        Ok(())
    }

    /// One bare `mj_step` with the current controls (for benchmarks of the raw simulator).
    pub fn mj_step(&mut self) {
        self.data.step();
    }

    /// A bare `mj_rnePostConstraint` (for benchmarks of the raw simulator).
    pub fn rne_post_constraint(&mut self) {
        self.data.rne_post_constraint();
    }

    /// Write the controls without stepping (for benchmarks of the raw simulator).
    pub fn set_ctrl(&mut self, ctrl: &[f64]) {
        self.data.ctrl_mut().copy_from_slice(ctrl);
    }

    fn warning_counts(&self) -> [i32; mjtWarning::mjNWARNING as usize] {
        let w = self.data.warning();
        std::array::from_fn(|i| w[i].number)
    }

    fn restore(&mut self, time_s: f64) {
        self.data.qpos_mut().copy_from_slice(&self.good_qpos);
        self.data.qvel_mut().copy_from_slice(&self.good_qvel);
        self.data.set_time(time_s);
        self.data.forward();
    }
}
