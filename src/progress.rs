//! Progress of a long render on stderr: an indicatif bar when stderr is a
//! terminal, plain periodic lines otherwise (CI logs keep them readable:
//! no carriage returns), nothing when quiet.

use std::io::Write;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How progress is shown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// A redrawn bar (stderr is a terminal).
    Bar,
    /// A line every `every`.
    Lines {
        every: Duration,
    },
    Quiet,
}

/// What the render runs towards: the bar's length and the ETA.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Target {
    /// Samples per pixel in all (counting those resumed from a state).
    Spp(u32),
    /// Seconds of rendering in this run.
    Seconds(f64),
    /// An error target: no length, no ETA.
    Open,
}

/// One report: where the render stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Samples per pixel in all.
    pub spp: u32,
    /// Of those, added by this run.
    pub spp_this_run: u32,
    pub elapsed: Duration,
    /// Samples (paths) per second in this run, all pixels.
    pub samples_per_second: f64,
    /// The latest reference-free relMSE estimate, when one was made.
    pub estimate: Option<f64>,
}

pub struct Progress {
    mode: Mode,
    target: Target,
    bar: Option<ProgressBar>,
    last_line: Instant,
}

impl Progress {
    pub fn new(mode: Mode, target: Target) -> Self {
        let bar = (mode == Mode::Bar).then(|| {
            let len = match target {
                Target::Spp(n) => u64::from(n),
                Target::Seconds(s) => (s * 10.0).ceil() as u64,
                Target::Open => 0,
            };
            let bar = if len > 0 {
                ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr())
            } else {
                ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
            };
            let template = match target {
                Target::Spp(_) => "{bar:30} {pos}/{len} spp  {msg}",
                Target::Seconds(_) => "{bar:30} {msg}",
                Target::Open => "{spinner} {msg}",
            };
            bar.set_style(ProgressStyle::with_template(template).expect("valid template"));
            bar
        });
        Progress {
            mode,
            target,
            bar,
            last_line: Instant::now(),
        }
    }

    /// Seconds left, when the target tells.
    fn eta(&self, r: &Report) -> Option<f64> {
        match self.target {
            Target::Spp(n) if r.spp_this_run > 0 => {
                let per_spp = r.elapsed.as_secs_f64() / f64::from(r.spp_this_run);
                Some(per_spp * f64::from(n.saturating_sub(r.spp)))
            }
            Target::Seconds(s) => Some((s - r.elapsed.as_secs_f64()).max(0.0)),
            _ => None,
        }
    }

    /// The report as text (without the bar).
    pub fn describe(&self, r: &Report) -> String {
        let mut text = match self.target {
            Target::Spp(n) if self.bar.is_none() => format!(
                "{}/{n} spp ({:.0}%), {:.1} s",
                r.spp,
                100.0 * f64::from(r.spp) / f64::from(n.max(1)),
                r.elapsed.as_secs_f64()
            ),
            _ if self.bar.is_none() => format!("{} spp, {:.1} s", r.spp, r.elapsed.as_secs_f64()),
            Target::Spp(_) => format!("{:.1} s", r.elapsed.as_secs_f64()),
            _ => format!("{} spp, {:.1} s", r.spp, r.elapsed.as_secs_f64()),
        };
        if let Some(eta) = self.eta(r) {
            text += &format!(", ETA {eta:.0} s");
        }
        text += &format!(", {:.2} Msamples/s", r.samples_per_second / 1e6);
        if let Some(e) = r.estimate {
            text += &format!(", est. relMSE {e:.2e}");
        }
        text
    }

    /// Shows `r`: redraws the bar, or prints a line when one is due.
    pub fn update(&mut self, r: &Report) {
        match self.mode {
            Mode::Quiet => {}
            Mode::Bar => {
                let bar = self.bar.as_ref().expect("bar mode has a bar");
                match self.target {
                    Target::Spp(_) => bar.set_position(u64::from(r.spp)),
                    Target::Seconds(_) => bar.set_position((r.elapsed.as_secs_f64() * 10.0) as u64),
                    Target::Open => bar.tick(),
                }
                bar.set_message(self.describe(r));
            }
            Mode::Lines { every } => {
                if self.last_line.elapsed() >= every {
                    self.last_line = Instant::now();
                    let mut err = std::io::stderr().lock();
                    let _ = writeln!(err, "caustica: {}", self.describe(r));
                }
            }
        }
    }

    /// Prints a message without tearing the bar.
    pub fn note(&self, message: &str) {
        match (&self.bar, self.mode) {
            (_, Mode::Quiet) => {}
            (Some(bar), _) => bar.println(format!("caustica: {message}")),
            (None, _) => eprintln!("caustica: {message}"),
        }
    }

    /// Removes the bar (the summary line follows on stdout).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
