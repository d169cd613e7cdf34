//! The `caustica` command line: parse arguments, call the library, report
//! errors. Input errors (bad scene, bad option, unwritable output) exit with
//! code 2, device failures with 1.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use caustica::film::Format;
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
        /// Default: the scene's name with .png, in the current directory.
        #[arg(short = 'o', long = "output")]
        outputs: Vec<PathBuf>,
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
}

#[derive(Args)]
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
}

impl OverrideArgs {
    fn to_overrides(&self) -> Overrides {
        Overrides {
            spp: self.spp,
            width: self.width,
            height: self.height,
            seed: self.seed,
            max_bounces: self.max_bounces,
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => render(None, &OverrideArgs::none(), &[PathBuf::from("caustica.png")]),
        Some(Command::Render {
            scene,
            overrides,
            outputs,
        }) => render(Some(&scene), &overrides, &outputs),
        Some(Command::Bench {
            scene,
            overrides,
            repeat,
        }) => bench(&scene, &overrides, repeat),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("caustica: error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}

impl OverrideArgs {
    fn none() -> Self {
        OverrideArgs {
            spp: None,
            width: None,
            height: None,
            seed: None,
            max_bounces: None,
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

fn render(path: Option<&Path>, overrides: &OverrideArgs, outputs: &[PathBuf]) -> caustica::Result<()> {
    let scene = load(path, overrides)?;
    let default_output;
    let outputs = if outputs.is_empty() {
        let stem = path.and_then(Path::file_stem).unwrap_or("caustica".as_ref());
        default_output = [PathBuf::from(stem).with_extension("png")];
        &default_output[..]
    } else {
        outputs
    };
    // Reject bad output names before spending time on the render.
    for o in outputs {
        Format::from_path(o)?;
    }

    let (device, queue, info) = caustica::device::create_device()?;
    let mut renderer = Renderer::new(&device, &queue, &scene)?;
    let start = Instant::now();
    let show_progress = std::io::stderr().is_terminal();
    let acc = caustica::render(&mut renderer, scene.render.spp, |done, total| {
        if show_progress {
            eprint!("\r{done}/{total} spp, {:.1} s", start.elapsed().as_secs_f64());
            let _ = std::io::stderr().flush();
        }
    })?;
    let seconds = start.elapsed().as_secs_f64();
    if show_progress {
        eprintln!();
    }
    let image = acc.image();
    for o in outputs {
        image.save(o, scene.film.exposure, scene.film.gamma)?;
    }
    let samples = f64::from(acc.samples) * f64::from(acc.width) * f64::from(acc.height);
    println!(
        "{}x{} {} spp in {seconds:.2} s ({:.2} Msamples/s on {}), {} non-finite samples dropped -> {}",
        acc.width,
        acc.height,
        acc.samples,
        samples / seconds / 1e6,
        info.name,
        acc.nonfinite,
        outputs
            .iter()
            .map(|o| o.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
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
