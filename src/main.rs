//! The `caustica` command line: parse arguments, call the library, report
//! errors. Input errors (bad scene, bad option, unwritable output) exit with
//! code 2, device failures with 1.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use caustica::film::Format;
use caustica::progress;
use caustica::state::State;
use caustica::{Error, Overrides, Renderer, Scene};
use clap::{Args, Parser, Subcommand};

/// A physically based path tracer on WGSL compute shaders (wgpu, Vulkan).
///
/// With no arguments, renders the embedded default scene (the seed's three
/// spheres) to caustica.png.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file to PNG (display) and/or EXR (linear radiance).
    Render {
        /// The scene file (TOML).
        scene: PathBuf,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// Output file; .png or .exr picks the format. May be repeated.
        /// Default: the scene's name with .png, in the current directory
        /// (none with --state-out).
        #[arg(short = 'o', long = "output")]
        outputs: Vec<PathBuf>,
        #[command(flatten)]
        budget: BudgetArgs,
        #[command(flatten)]
        long: LongRunArgs,
    },
    /// Merge the states of a render split over many machines (disjoint
    /// sample ranges, or seeds of their own) into one image: exact,
    /// count-weighted per half stream.
    Merge {
        /// State files written by `render --state-out` or `--checkpoint`.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output image; .png or .exr picks the format. May be repeated.
        #[arg(short = 'o', long = "output", required = true)]
        outputs: Vec<PathBuf>,
        /// Also write the merged state (to merge further).
        #[arg(long)]
        state_out: Option<PathBuf>,
    },
    /// Translate a Mitsuba 3 XML or glTF 2.0 scene into caustica's TOML
    /// (the scene `render` would draw from it; file paths made absolute).
    Convert {
        /// The scene (.xml, .gltf, .glb).
        input: PathBuf,
        /// The TOML to write.
        #[arg(short = 'o', long = "output")]
        output: PathBuf,
    },
    /// Watch the render converge in a window (S save, R restart, E
    /// exposure, drag to orbit, wheel to dolly, Esc quit).
    #[cfg(feature = "window")]
    Preview {
        /// The scene file (TOML); the embedded default scene without one.
        scene: Option<PathBuf>,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// Where S saves: STEM.png (as shown) and STEM.exr (linear).
        /// Default: the scene's name in the current directory.
        #[arg(short = 'o', long = "output", value_name = "STEM")]
        output: Option<PathBuf>,
        /// Once --spp samples are in, save (as S) and close the window.
        #[arg(long)]
        exit_when_done: bool,
    },
    /// Render progressively and record error against run time at
    /// log-spaced checkpoints (1, 2, 4, ... spp) as CSV:
    /// wall_s,spp,est_relmse,true_relmse,display_rmse (the last two with
    /// --reference).
    Converge {
        /// The scene file (TOML).
        scene: PathBuf,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// A reference image (linear EXR, any renderer of the same
        /// conventions) for the true relMSE and display RMSE.
        #[arg(long)]
        reference: Option<PathBuf>,
        /// Seconds of rendering to record.
        #[arg(long, default_value_t = 30.0)]
        time: f64,
        /// Where to write the CSV (default: standard output).
        #[arg(long)]
        csv: Option<PathBuf>,
        /// A log-log PNG of the errors against wall time, with a slope -1 guide.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Measure samples per second on a scene (no image written).
    Bench {
        /// The scene file (TOML).
        scene: PathBuf,
        #[command(flatten)]
        overrides: OverrideArgs,
        /// Timed repetitions; the median and best are reported.
        #[arg(long, default_value_t = 3)]
        repeat: u32,
    },
    /// Measure closest-hit and any-hit rays per second on the scene's
    /// triangles (spheres left out): primary rays of its camera and
    /// uniformly random rays in the triangles' bounding box.
    BenchRays {
        /// The scene file (TOML).
        scene: PathBuf,
        /// Rays per set.
        #[arg(long, default_value_t = 1_000_000)]
        rays: usize,
        /// Timed repetitions per query; the median and best are reported.
        #[arg(long, default_value_t = 5)]
        repeat: u32,
        /// Also write the triangles, the rays and the results into this
        /// directory, for benches/embree/bench_rays.py.
        #[arg(long)]
        write: Option<PathBuf>,
    },
}

/// Stopping rules beside --spp: the first one reached ends the render.
/// With --time or --target-error the scene file's spp is no limit (an
/// explicit --spp still is).
#[derive(Args, Default)]
struct BudgetArgs {
    /// Stop after this many seconds of rendering.
    #[arg(long = "time")]
    seconds: Option<f64>,
    /// Stop once the estimated relMSE (from two independent half streams)
    /// is at most this.
    #[arg(long)]
    target_error: Option<f64>,
}

/// Default seconds between checkpoints, previews and progress lines.
const CHECKPOINT_EVERY: f64 = 60.0;
const PREVIEW_EVERY: f64 = 2.0;
const PROGRESS_EVERY: f64 = 10.0;

/// Long renders: progress, previews, checkpoints, parts of split renders.
#[derive(Args)]
struct LongRunArgs {
    /// Write the accumulation state here every --checkpoint-every seconds,
    /// at the end, and when interrupted (Ctrl-C, SIGTERM), atomically.
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Seconds between checkpoints.
    #[arg(long, default_value_t = CHECKPOINT_EVERY)]
    checkpoint_every: f64,
    /// Continue the render saved in this state (same scene and options);
    /// --spp counts the samples already in it.
    #[arg(long)]
    resume: Option<PathBuf>,
    /// Write the final state here (a part of a split render, for `merge`).
    #[arg(long)]
    state_out: Option<PathBuf>,
    /// Render only the sample indices FROM..TO of the seed (one part of a
    /// render split over machines; replaces --spp).
    #[arg(long, value_name = "FROM..TO")]
    samples: Option<String>,
    /// Rewrite this PNG as the render goes (atomically, for a viewer that
    /// reloads it).
    #[arg(long)]
    preview: Option<PathBuf>,
    /// Seconds between previews.
    #[arg(long, default_value_t = PREVIEW_EVERY)]
    preview_every: f64,
    /// Seconds between progress lines when stderr is not a terminal.
    #[arg(long, default_value_t = PROGRESS_EVERY)]
    progress_every: f64,
    /// No progress output (errors and the summary line only).
    #[arg(short, long)]
    quiet: bool,
}

/// What the bare `caustica` (no subcommand) uses: clap's defaults.
impl Default for LongRunArgs {
    fn default() -> Self {
        LongRunArgs {
            checkpoint: None,
            checkpoint_every: CHECKPOINT_EVERY,
            resume: None,
            state_out: None,
            samples: None,
            preview: None,
            preview_every: PREVIEW_EVERY,
            progress_every: PROGRESS_EVERY,
            quiet: false,
        }
    }
}

#[derive(Args, Default)]
struct OverrideArgs {
    /// Samples per pixel.
    #[arg(long)]
    spp: Option<u32>,
    /// Image width in pixels.
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long)]
    height: Option<u32>,
    /// Random seed.
    #[arg(long)]
    seed: Option<u32>,
    /// Maximum surface interactions per path (default: the scene's, else unbounded).
    #[arg(long)]
    max_bounces: Option<u32>,
    /// Sample generator (default: the scene's, else sobol).
    #[arg(long, value_enum)]
    sampler: Option<caustica::scene::SamplerKind>,
    /// Which delta lights each path vertex sends a shadow ray to (default:
    /// the scene's, else auto).
    #[arg(long, value_enum)]
    light_selection: Option<caustica::scene::LightSelection>,
    /// Adaptive sampling: each 8x8 tile renders at its own rate, from its
    /// estimated error; --spp is then the mean over the image.
    #[arg(long)]
    adaptive: bool,
}

impl OverrideArgs {
    fn to_overrides(&self) -> Overrides {
        Overrides {
            spp: self.spp,
            width: self.width,
            height: self.height,
            seed: self.seed,
            max_bounces: self.max_bounces,
            sampler: self.sampler,
            light_selection: self.light_selection,
            adaptive: self.adaptive.then_some(true),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => render(
            None,
            &OverrideArgs::default(),
            &[PathBuf::from("caustica.png")],
            &BudgetArgs::default(),
            &LongRunArgs::default(),
        ),
        Some(Command::Render {
            scene,
            overrides,
            outputs,
            budget,
            long,
        }) => render(Some(&scene), &overrides, &outputs, &budget, &long),
        #[cfg(feature = "window")]
        Some(Command::Preview {
            scene,
            overrides,
            output,
            exit_when_done,
        }) => preview(scene.as_deref(), &overrides, output, exit_when_done).map(|()| Finish::Done),
        Some(Command::Merge {
            parts,
            outputs,
            state_out,
        }) => merge(&parts, &outputs, state_out.as_deref()).map(|()| Finish::Done),
        Some(Command::Convert { input, output }) => convert(&input, &output).map(|()| Finish::Done),
        Some(Command::Converge {
            scene,
            overrides,
            reference,
            time,
            csv,
            plot,
        }) => converge(
            &scene,
            &overrides,
            reference.as_deref(),
            time,
            csv.as_deref(),
            plot.as_deref(),
        )
        .map(|()| Finish::Done),
        Some(Command::Bench {
            scene,
            overrides,
            repeat,
        }) => bench(&scene, &overrides, repeat).map(|()| Finish::Done),
        Some(Command::BenchRays {
            scene,
            rays,
            repeat,
            write,
        }) => bench_rays(&scene, rays, repeat, write.as_deref()).map(|()| Finish::Done),
    };
    match result {
        Ok(Finish::Done) => ExitCode::SUCCESS,
        // 128 + the signal's number, as a shell reports a process it ended.
        Ok(Finish::Signal(n)) => ExitCode::from(128 + n as u8),
        Err(e) => {
            eprintln!("caustica: error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}

/// Loads a scene (or the embedded default) and applies the overrides.
fn load(path: Option<&Path>, overrides: &OverrideArgs) -> caustica::Result<Scene> {
    let mut scene = match path {
        Some(p) => caustica::scene::load(p)?,
        None => caustica::scene::parse(caustica::scene::DEFAULT_SCENE, "<default scene>")?,
    };
    overrides.to_overrides().apply(&mut scene)?;
    for w in &scene.warnings {
        eprintln!("caustica: warning: {w}");
    }
    Ok(scene)
}

/// How a command ended when it did not fail.
enum Finish {
    Done,
    /// Stopped by this signal (SIGINT, SIGTERM) after saving its work.
    Signal(i32),
}

/// Ctrl-C and SIGTERM: the first asks the render to stop after the
/// dispatch in flight (its image and state are then written); a second
/// Ctrl-C exits at once.
struct Signals {
    interrupt: Arc<AtomicBool>,
    terminate: Arc<AtomicBool>,
}

impl Signals {
    fn register() -> caustica::Result<Signals> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let interrupt = Arc::new(AtomicBool::new(false));
        let terminate = Arc::new(AtomicBool::new(false));
        let fail = |e: std::io::Error| Error::Gpu(format!("cannot install signal handlers: {e}"));
        // Registered first, so it sees the flag as the previous signal
        // left it: exit only when a first Ctrl-C already set it.
        signal_hook::flag::register_conditional_shutdown(SIGINT, 130, Arc::clone(&interrupt)).map_err(fail)?;
        signal_hook::flag::register(SIGINT, Arc::clone(&interrupt)).map_err(fail)?;
        signal_hook::flag::register(SIGTERM, Arc::clone(&terminate)).map_err(fail)?;
        Ok(Signals { interrupt, terminate })
    }

    /// The signal received, if any.
    fn received(&self) -> Option<i32> {
        if self.interrupt.load(Ordering::Relaxed) {
            Some(signal_hook::consts::SIGINT)
        } else if self.terminate.load(Ordering::Relaxed) {
            Some(signal_hook::consts::SIGTERM)
        } else {
            None
        }
    }
}

/// Parses `--samples FROM..TO` (TO > FROM).
fn sample_range(text: &str) -> caustica::Result<(u32, u32)> {
    let bad = |m: String| Error::invalid("command line", "--samples", m);
    let (from, to) = text
        .split_once("..")
        .ok_or_else(|| bad(format!("expected FROM..TO (sample indices, e.g. 0..256), got `{text}`")))?;
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .map_err(|e| bad(format!("`{v}` is not a sample index: {e}")))
    };
    let (from, to) = (parse(from)?, parse(to)?);
    if to <= from {
        return Err(bad(format!("the range {from}..{to} is empty")));
    }
    Ok((from, to))
}

/// Fault injection for tests: destroy the device once this many samples
/// per pixel are in (tests/device_lost.rs).
const LOSE_DEVICE_ENV: &str = "CAUSTICA_TEST_LOSE_DEVICE_AT_SPP";

/// Seconds options (`--checkpoint-every`, ...) must be positive and finite.
fn check_interval(flag: &str, t: f64) -> caustica::Result<Duration> {
    if t.is_finite() && t > 0.0 {
        Ok(Duration::from_secs_f64(t))
    } else {
        Err(Error::invalid(
            "command line",
            flag,
            format!("must be a positive number of seconds, got {t}"),
        ))
    }
}

fn render(
    path: Option<&Path>,
    overrides: &OverrideArgs,
    outputs: &[PathBuf],
    budget: &BudgetArgs,
    long: &LongRunArgs,
) -> caustica::Result<Finish> {
    let scene = load(path, overrides)?;
    let default_output;
    let outputs = if outputs.is_empty() && long.state_out.is_none() {
        let stem = path.and_then(Path::file_stem).unwrap_or("caustica".as_ref());
        default_output = [PathBuf::from(stem).with_extension("png")];
        &default_output[..]
    } else {
        // A part of a split render (--state-out) writes no image unless
        // asked: `merge` makes the image.
        outputs
    };
    // Reject bad output names, budgets and states before spending time on
    // the render.
    for o in outputs {
        Format::from_path(o)?;
    }
    if let Some(p) = &long.preview {
        if Format::from_path(p)? != Format::Png {
            return Err(Error::invalid(
                "command line",
                format!("--preview {}", p.display()),
                "the preview is a .png",
            ));
        }
    }
    let checkpoint_every = check_interval("--checkpoint-every", long.checkpoint_every)?;
    let preview_every = check_interval("--preview-every", long.preview_every)?;
    let progress_every = check_interval("--progress-every", long.progress_every)?;
    if let Some(t) = budget.seconds {
        check_seconds(t)?;
    }
    if let Some(e) = budget.target_error {
        if !(e.is_finite() && e > 0.0) {
            return Err(Error::invalid(
                "command line",
                "--target-error",
                format!("must be a positive relMSE, got {e}"),
            ));
        }
    }
    let range = long.samples.as_deref().map(sample_range).transpose()?;
    if range.is_some() && (overrides.spp.is_some() || long.resume.is_some()) {
        return Err(Error::invalid(
            "command line",
            "--samples",
            "gives the samples to render: not with --spp or --resume",
        ));
    }
    if scene.render.adaptive
        && (range.is_some() || long.resume.is_some() || long.checkpoint.is_some() || long.state_out.is_some())
    {
        return Err(Error::invalid(
            "command line",
            "--adaptive (or render.adaptive)",
            "renders each tile a count of its own: not with --samples, --resume, --checkpoint or --state-out",
        ));
    }
    let resumed = long.resume.as_deref().map(State::read).transpose()?;
    let spp_limit = match range {
        Some((from, to)) => Some(to - from),
        None if budget.seconds.is_some() || budget.target_error.is_some() => overrides.spp,
        None => Some(scene.render.spp),
    };
    let limits = caustica::Budget {
        spp: spp_limit,
        seconds: budget.seconds,
        target_rel_mse: budget.target_error,
    };

    let (device, queue, info) = caustica::device::create_device()?;
    let mut renderer = Renderer::new(&device, &queue, &scene)?;
    if let (Some(state), Some(p)) = (&resumed, &long.resume) {
        renderer.resume(state).map_err(|message| Error::State {
            path: p.clone(),
            message,
        })?;
    }
    if let Some((from, _)) = range {
        renderer.start_at(from)?;
    }
    let state_of = |acc: caustica::Accumulation, fingerprint| State {
        fingerprint,
        exposure: scene.film.exposure,
        gamma: scene.film.gamma,
        acc,
    };
    let signals = Signals::register()?;
    let mode = if long.quiet {
        progress::Mode::Quiet
    } else if std::io::stderr().is_terminal() {
        progress::Mode::Bar
    } else {
        progress::Mode::Lines { every: progress_every }
    };
    let target = match (limits.spp, limits.seconds) {
        (Some(n), _) => progress::Target::Spp(n),
        (None, Some(t)) => progress::Target::Seconds(t),
        (None, None) => progress::Target::Open,
    };
    let mut progress = progress::Progress::new(mode, target);
    let resumed_spp = renderer.samples();
    let pixels = f64::from(scene.film.width) * f64::from(scene.film.height);
    let fingerprint = renderer.fingerprint();
    let (mut last_checkpoint, mut last_preview, mut last_estimate) = (Instant::now(), Instant::now(), Instant::now());
    let mut estimate = None;
    // The error estimate reads the film back: at most every 2 s, and
    // rarer when a read-back is slow (big films), so it costs under 5%.
    let mut estimate_every = Duration::from_secs(2);
    // Fault injection for the tests: the device is destroyed once this many
    // samples per pixel are in, as a driver reset would leave it.
    let lose_device_at: Option<u32> = std::env::var(LOSE_DEVICE_ENV).ok().and_then(|v| v.parse().ok());
    // The latest film read back, kept (without a checkpoint file to hold
    // it) so a lost device still leaves the image so far.
    let mut so_far: Option<caustica::Accumulation> = None;
    let rendered = caustica::render_budget(&mut renderer, &limits, |r, elapsed| {
        if signals.received().is_some() {
            return Ok(true);
        }
        if lose_device_at.is_some_and(|n| r.samples() >= n) {
            r.device().destroy();
        }
        let checkpoint_due = long.checkpoint.is_some() && last_checkpoint.elapsed() >= checkpoint_every;
        let preview_due = long.preview.is_some() && last_preview.elapsed() >= preview_every;
        let estimate_due = mode != progress::Mode::Quiet && last_estimate.elapsed() >= estimate_every;
        if checkpoint_due || preview_due || estimate_due {
            let start = Instant::now();
            let acc = r.read_back()?;
            estimate_every = estimate_every.max(start.elapsed() * 20);
            last_estimate = Instant::now();
            estimate = caustica::metrics::estimated_rel_mse(&acc);
            if preview_due {
                last_preview = Instant::now();
                acc.image()
                    .save(long.preview.as_deref().unwrap(), scene.film.exposure, scene.film.gamma)?;
            }
            if checkpoint_due {
                last_checkpoint = Instant::now();
                state_of(acc, fingerprint).write(long.checkpoint.as_deref().unwrap())?;
            } else if long.checkpoint.is_none() {
                so_far = Some(acc);
            }
        }
        let this_run = r.samples() - resumed_spp;
        progress.update(&progress::Report {
            spp: r.samples(),
            spp_this_run: this_run,
            elapsed,
            samples_per_second: f64::from(this_run) * pixels / elapsed.as_secs_f64().max(1e-9),
            estimate,
        });
        Ok(false)
    });
    // A device lost mid-render: nothing more can be read from it; the last
    // checkpoint on disk (written whole, then renamed) holds the work, and
    // the image so far is written beside each output.
    let (acc, took, stop) = rendered.map_err(|e| match e {
        Error::Gpu(message) => Error::Gpu(lost_device_note(message, long, so_far, outputs, &scene)),
        e => e,
    })?;
    progress.finish();
    let seconds = took.as_secs_f64();
    let image = acc.image();
    for o in outputs {
        image.save(o, scene.film.exposure, scene.film.gamma)?;
    }
    if let Some(p) = &long.preview {
        image.save(p, scene.film.exposure, scene.film.gamma)?;
    }
    let state_paths: Vec<&PathBuf> = [&long.checkpoint, &long.state_out].into_iter().flatten().collect();
    if !state_paths.is_empty() {
        let state = state_of(acc.clone(), fingerprint);
        for p in &state_paths {
            state.write(p)?;
        }
    }
    let samples = f64::from(acc.samples - resumed_spp) * f64::from(acc.width) * f64::from(acc.height);
    let estimate = caustica::metrics::estimated_rel_mse(&acc).map_or("n/a (1 spp)".to_string(), |e| format!("{e:.3e}"));
    let written: Vec<String> = outputs
        .iter()
        .chain(state_paths)
        .map(|o| o.display().to_string())
        .collect();
    println!(
        "{}x{} {} spp in {seconds:.2} s ({:.2} Msamples/s on {}), estimated relMSE {estimate}, {} non-finite samples dropped{}{} -> {}",
        acc.width,
        acc.height,
        acc.samples,
        samples / seconds / 1e6,
        info.name,
        acc.nonfinite,
        cut_note(&acc),
        if resumed_spp > 0 {
            format!(", {resumed_spp} spp of them resumed")
        } else {
            String::new()
        },
        written.join(", ")
    );
    if stop == caustica::Stop::Interrupted {
        let signal = signals.received().unwrap_or(signal_hook::consts::SIGINT);
        eprintln!(
            "caustica: stopped by {} at {} spp; the image so far is written{}",
            if signal == signal_hook::consts::SIGTERM {
                "SIGTERM"
            } else {
                "Ctrl-C"
            },
            acc.samples,
            match &long.checkpoint {
                Some(p) => format!(", and its state: continue with --resume {}", p.display()),
                None => String::new(),
            }
        );
        return Ok(Finish::Signal(signal));
    }
    Ok(Finish::Done)
}

/// What a device failure mid-render leaves: the last checkpoint (to
/// resume) and the image so far (the checkpoint's, else the latest film
/// read back), written as `<output>.partial.<ext>` beside each output; the
/// outputs themselves are not written. Returns `message` with both named.
fn lost_device_note(
    message: String,
    long: &LongRunArgs,
    so_far: Option<caustica::Accumulation>,
    outputs: &[PathBuf],
    scene: &caustica::Scene,
) -> String {
    let mut note = message;
    let checkpoint = long.checkpoint.as_ref().filter(|p| p.exists());
    if let Some(path) = checkpoint {
        note.push_str(&format!(
            "; the last checkpoint {} holds the samples up to then: go on with `--resume {}`",
            path.display(),
            path.display()
        ));
    }
    let acc = match checkpoint {
        Some(path) => State::read(path).ok().map(|s| s.acc),
        None => so_far,
    };
    let Some(acc) = acc.filter(|a| a.samples > 0) else {
        return note;
    };
    let image = acc.image();
    let mut written = Vec::new();
    for o in outputs {
        let partial = o.with_extension(format!(
            "partial.{}",
            o.extension().and_then(|e| e.to_str()).unwrap_or("png")
        ));
        match image.save(&partial, scene.film.exposure, scene.film.gamma) {
            Ok(()) => written.push(partial.display().to_string()),
            Err(e) => note.push_str(&format!("; the image so far could not be written: {e}")),
        }
    }
    if !written.is_empty() {
        note.push_str(&format!(
            "; the image so far ({} spp) is in {}",
            acc.samples,
            written.join(", ")
        ));
    }
    note
}

/// `caustica convert`: a Mitsuba XML or glTF scene as TOML, checked to load as
/// caustica would render it, written whole or not at all.
fn convert(input: &Path, output: &Path) -> caustica::Result<()> {
    let converted = caustica::scene::file::convert(input)?;
    // The TOML must load (meshes, textures, values) before it is written.
    caustica::scene::parse_in(
        &converted.toml,
        &format!("{} (as converted to TOML)", input.display()),
        input.parent().unwrap_or(Path::new(".")),
    )?;
    for w in &converted.warnings {
        eprintln!("caustica: warning: {w}");
    }
    caustica::film::write_atomically(output, |tmp| std::fs::write(tmp, &converted.toml))?;
    println!("{} -> {}", input.display(), output.display());
    Ok(())
}

/// `caustica preview`: the live window.
#[cfg(feature = "window")]
fn preview(
    path: Option<&Path>,
    overrides: &OverrideArgs,
    output: Option<PathBuf>,
    exit_when_done: bool,
) -> caustica::Result<()> {
    let scene = load(path, overrides)?;
    if exit_when_done && overrides.spp.is_none() {
        return Err(Error::invalid(
            "command line",
            "--exit-when-done",
            "needs --spp (the samples to wait for)",
        ));
    }
    let stem = output.unwrap_or_else(|| PathBuf::from(path.and_then(Path::file_stem).unwrap_or("caustica".as_ref())));
    let summary = caustica::preview::run(
        scene,
        caustica::preview::PreviewOptions {
            spp: overrides.spp,
            save_stem: stem,
            exit_when_done,
        },
    )?;
    println!(
        "preview on {}: {} frames presented, {} spp{}",
        summary.adapter,
        summary.frames,
        summary.spp,
        if summary.saved.is_empty() {
            String::new()
        } else {
            format!(
                " -> {}",
                summary
                    .saved
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    Ok(())
}

/// `caustica merge`: the parts' states into one image (and state).
fn merge(parts: &[PathBuf], outputs: &[PathBuf], state_out: Option<&Path>) -> caustica::Result<()> {
    for o in outputs {
        Format::from_path(o)?;
    }
    let states = parts
        .iter()
        .map(|p| State::read(p).map(|s| (p.clone(), s)))
        .collect::<caustica::Result<Vec<_>>>()?;
    let merged = caustica::state::merge(&states)?;
    let image = merged.acc.image();
    for o in outputs {
        image.save(o, merged.exposure, merged.gamma)?;
    }
    if let Some(p) = state_out {
        merged.write(p)?;
    }
    let estimate =
        caustica::metrics::estimated_rel_mse(&merged.acc).map_or("n/a (1 spp)".to_string(), |e| format!("{e:.3e}"));
    let ranges: Vec<String> = merged.acc.ranges.iter().map(ToString::to_string).collect();
    println!(
        "merged {} parts: {}x{} {} spp ({}), estimated relMSE {estimate}, {} non-finite samples dropped -> {}",
        parts.len(),
        merged.acc.width,
        merged.acc.height,
        merged.acc.samples,
        ranges.join(", "),
        merged.acc.nonfinite,
        outputs
            .iter()
            .map(|o| o.display().to_string())
            .chain(state_out.map(|p| p.display().to_string()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

/// What the device's loop limit cost, for the summary line (nothing when
/// it never struck).
fn cut_note(acc: &caustica::Accumulation) -> String {
    let mut note = String::new();
    if acc.truncated > 0 {
        note += &format!(
            ", {} samples cut short by the device's loop limit and rendered again",
            acc.truncated
        );
    }
    if acc.skipped > 0 {
        note += &format!(
            ", {} samples skipped (cut short even alone; missing from their pixels)",
            acc.skipped
        );
    }
    note
}

/// `--time` must be a positive, finite number of seconds.
fn check_seconds(t: f64) -> caustica::Result<()> {
    if t.is_finite() && t > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            "command line",
            "--time",
            format!("must be a positive number of seconds, got {t}"),
        ))
    }
}

fn converge(
    path: &Path,
    overrides: &OverrideArgs,
    reference: Option<&Path>,
    time: f64,
    csv: Option<&Path>,
    plot: Option<&Path>,
) -> caustica::Result<()> {
    let scene = load(Some(path), overrides)?;
    if let Some(p) = plot {
        if Format::from_path(p)? != Format::Png {
            return Err(Error::invalid(
                "command line",
                format!("--plot {}", p.display()),
                "the plot is a .png",
            ));
        }
    }
    check_seconds(time)?;
    let reference = match reference {
        Some(r) => {
            let img = caustica::Image::load_exr(r)?;
            if (img.width, img.height) != (scene.film.width, scene.film.height) {
                return Err(Error::invalid(
                    "command line",
                    format!("--reference {}", r.display()),
                    format!(
                        "is {}x{}, the render is {}x{}",
                        img.width, img.height, scene.film.width, scene.film.height
                    ),
                ));
            }
            Some(img)
        }
        None => None,
    };
    let (device, queue, _) = caustica::device::create_device()?;
    let mut renderer = Renderer::new(&device, &queue, &scene)?;
    let mut pacer = caustica::Pacer::default();
    let mut rows = vec!["wall_s,spp,est_relmse,true_relmse,display_rmse".to_string()];
    let mut estimated = Vec::new();
    let mut true_errors = Vec::new();
    let mut next = Some(1u32);
    // Wall time counts dispatches only: reading back and measuring at each
    // checkpoint is bookkeeping, not rendering.
    while let Some(checkpoint) = next.filter(|_| pacer.busy.as_secs_f64() < time) {
        while renderer.samples() < checkpoint {
            let left = checkpoint - renderer.samples();
            pacer.step(&mut renderer, left)?;
        }
        let acc = renderer.read_back()?;
        let wall = pacer.busy.as_secs_f64();
        let est_value = caustica::metrics::estimated_rel_mse(&acc);
        let est = est_value.map_or(String::new(), |e| format!("{e:.6e}"));
        if let Some(e) = est_value {
            estimated.push((wall, e));
        }
        let (true_relmse, display) = match &reference {
            Some(r) => {
                let img = acc.image();
                let t = caustica::metrics::rel_mse(&img, r);
                true_errors.push((wall, t));
                let d = caustica::metrics::display_rmse(&img, r, scene.film.exposure, scene.film.gamma);
                (format!("{t:.6e}"), format!("{d:.6e}"))
            }
            None => (String::new(), String::new()),
        };
        rows.push(format!("{wall:.4},{},{est},{true_relmse},{display}", acc.samples));
        next = checkpoint.checked_mul(2);
    }
    if let Some(p) = plot {
        let mut series = vec![caustica::plot::Series {
            name: "caustica, estimated relMSE".into(),
            points: estimated,
        }];
        if !true_errors.is_empty() {
            series.insert(
                0,
                caustica::plot::Series {
                    name: "caustica, relMSE vs reference".into(),
                    points: true_errors,
                },
            );
        }
        let title = format!("{} ({}x{})", path.display(), scene.film.width, scene.film.height);
        caustica::plot::convergence_plot(p, &title, "relMSE", &series)?;
    }
    let text = rows.join("\n") + "\n";
    match csv {
        Some(p) => caustica::film::write_atomically(p, |tmp| std::fs::write(tmp, &text)),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn bench_rays(path: &Path, rays: usize, repeat: u32, write: Option<&Path>) -> caustica::Result<()> {
    use caustica::probe::Query;
    use caustica::raybench;
    if rays == 0 || rays > 1 << 24 {
        return Err(Error::invalid("command line", "--rays", "must be 1 to 16777216"));
    }
    if repeat == 0 {
        return Err(Error::invalid("command line", "--repeat", "must be at least 1"));
    }
    let mut scene = load(Some(path), &OverrideArgs::default())?;
    // Triangles only: what Embree traces too.
    scene.spheres.clear();
    let start = Instant::now();
    let flat = caustica::flatten::flatten(&scene);
    let build_s = start.elapsed().as_secs_f64();
    let sets = raybench::ray_sets(&scene, &flat, rays)?;
    let (device, queue, info) = caustica::device::create_device()?;
    println!(
        "{}: {} triangles, BVH build (flatten) {build_s:.3} s, {} nodes, {} bytes per triangle on the device; {} ({:?})",
        path.display(),
        flat.triangles.len(),
        flat.nodes.len(),
        flat.device_bytes() / flat.triangles.len().max(1),
        info.name,
        info.device_type,
    );
    let mut timings = Vec::new();
    for set in &sets {
        for query in [Query::Closest, Query::Any] {
            let t = raybench::time_query(&device, &queue, &scene, &flat, set, query, repeat)?;
            let (median, best) = t.mrays();
            println!(
                "{} {}: {} rays, {} hits, median {median:.3} Mrays/s, best {best:.3} Mrays/s over {repeat} runs",
                t.set,
                raybench::query_name(query),
                t.rays,
                t.hits
            );
            timings.push(t);
        }
    }
    if let Some(dir) = write {
        raybench::write_files(dir, &flat, &sets, &timings)?;
    }
    Ok(())
}

fn bench(path: &Path, overrides: &OverrideArgs, repeat: u32) -> caustica::Result<()> {
    if repeat == 0 {
        return Err(Error::invalid("command line", "--repeat", "must be at least 1"));
    }
    let start = Instant::now();
    let scene = load(Some(path), overrides)?;
    let load_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    let flat = caustica::flatten::flatten(&scene);
    let flatten_s = start.elapsed().as_secs_f64();
    let (device, queue, info) = caustica::device::create_device()?;
    let mut renderer = Renderer::with_flattened(&device, &queue, &scene, &flat)?;
    // Warm-up: pipeline compilation and first-dispatch costs stay out of the timing.
    renderer.accumulate(1)?;
    let mut rates = Vec::new();
    for _ in 0..repeat {
        renderer.reset()?;
        let start = Instant::now();
        let acc = caustica::render(&mut renderer, scene.render.spp, |_, _| {})?;
        let seconds = start.elapsed().as_secs_f64();
        let samples = f64::from(acc.samples) * f64::from(acc.width) * f64::from(acc.height);
        rates.push(samples / seconds);
    }
    rates.sort_by(f64::total_cmp);
    println!(
        "{}: {} triangles, {} spheres; load {load_s:.3} s, flatten (BVH build) {flatten_s:.3} s, {} BVH nodes",
        path.display(),
        scene.triangle_count(),
        scene.spheres.len(),
        flat.nodes.len(),
    );
    println!(
        "{}: {}x{} {} spp on {} ({:?}): median {:.3} Msamples/s, best {:.3} Msamples/s over {repeat} runs",
        path.display(),
        scene.film.width,
        scene.film.height,
        scene.render.spp,
        info.name,
        info.device_type,
        rates[rates.len() / 2] / 1e6,
        rates[rates.len() - 1] / 1e6,
    );
    Ok(())
}
