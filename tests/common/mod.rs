//! Helpers the integration tests share: run the built `psoc` binary in a folder, and insist
//! that it succeeded.

use std::path::Path;
use std::process::{Command, Output};

/// Run `psoc ARGS` in `cwd`.
pub fn psoc(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_psoc"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

/// Its stdout, after asserting a zero exit (the message shows stderr).
pub fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "exit {:?}: {}",
        o.status.code(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}
