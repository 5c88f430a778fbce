//! How a run tells its user about its epochs: a progress bar on a terminal (indicatif), plain
//! lines when asked or when not on a terminal, nothing in tests.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// How a run reports its epochs to the user: a progress bar (indicatif) on a terminal, plain
/// lines otherwise (or when asked), nothing in tests.
#[derive(Debug, Clone)]
pub struct Reporter {
    /// Prefix of each line (e.g. `seed 3`); empty for a single run.
    pub label: String,
    /// Print nothing.
    pub quiet: bool,
    /// The bar, on a terminal.
    bar: Option<ProgressBar>,
}

impl Reporter {
    /// A bar when stderr is a terminal and `plain` is false, else plain lines.
    pub fn auto(label: &str, plain: bool) -> Reporter {
        let tty = !plain && std::io::stderr().is_terminal();
        Reporter {
            label: label.to_string(),
            quiet: false,
            bar: tty.then(|| Self::new_bar(label)),
        }
    }

    /// Plain lines on stderr, one per epoch.
    pub fn plain(label: &str) -> Reporter {
        Reporter::auto(label, true)
    }

    /// One bar of several drawn together (parallel runs on a terminal).
    pub fn in_group(label: &str, group: &MultiProgress) -> Reporter {
        Reporter {
            label: label.to_string(),
            quiet: false,
            bar: Some(group.add(Self::new_bar(label))),
        }
    }

    /// A silent reporter (tests).
    pub fn quiet() -> Reporter {
        Reporter {
            label: String::new(),
            quiet: true,
            bar: None,
        }
    }

    fn new_bar(label: &str) -> ProgressBar {
        let bar = ProgressBar::hidden();
        let style =
            ProgressStyle::with_template("{prefix}[{bar:30}] epoch {pos}/{len} {msg} ({elapsed}, eta {eta})")
                .expect("valid template")
                .progress_chars("#>-");
        bar.set_style(style);
        if !label.is_empty() {
            bar.set_prefix(format!("[{label}] "));
        }
        bar
    }

    pub(super) fn epoch(&self, epoch: usize, total: usize, ret: f64, steps_per_s: f64) {
        if self.quiet {
            return;
        }
        match &self.bar {
            Some(bar) => {
                if bar.is_hidden() {
                    bar.set_draw_target(ProgressDrawTarget::stderr());
                }
                bar.set_length(total as u64);
                bar.set_position(epoch as u64);
                bar.set_message(format!("return {ret:>9.2}  {steps_per_s:>7.0} steps/s"));
                if epoch == total {
                    bar.finish();
                }
            }
            None => {
                let pre = if self.label.is_empty() {
                    String::new()
                } else {
                    format!("[{}] ", self.label)
                };
                eprintln!("{pre}epoch {epoch}/{total}: AverageReturn {ret:.3}, {steps_per_s:.0} env steps/s");
            }
        }
    }
}
