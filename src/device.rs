//! A headless wgpu device for the CLI and the tests (the library itself
//! takes any `&Device, &Queue`).

use crate::error::{Error, Result};

/// Where to get a software Vulkan driver when none is installed.
pub const DRIVER_HINT: &str = "no Vulkan adapter found: install a Vulkan driver, e.g. Mesa's \
software rasteriser lavapipe with `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu)";

/// A Vulkan instance (the only backend caustica builds).
pub fn create_instance() -> wgpu::Instance {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    wgpu::Instance::new(desc)
}

/// Opens the first Vulkan adapter (a GPU if present, else lavapipe) and a
/// device with the adapter's own limits, so large scenes get the largest
/// storage bindings the driver allows.
pub fn create_device() -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo)> {
    let (_, device, queue, info) = open(&create_instance(), None)?;
    Ok((device, queue, info))
}

/// Picks the Vulkan adapter at this index (as `vulkaninfo --summary` lists
/// them) instead of the first: one render process per GPU of a machine.
pub const ADAPTER_ENV: &str = "CAUSTICA_ADAPTER";

/// As [`create_device`] on `instance`, with an adapter that can present to
/// `surface` when one is given (the live preview's window), or the one
/// [`ADAPTER_ENV`] names.
pub fn open(
    instance: &wgpu::Instance,
    surface: Option<&wgpu::Surface<'_>>,
) -> Result<(wgpu::Adapter, wgpu::Device, wgpu::Queue, wgpu::AdapterInfo)> {
    let adapter = match std::env::var(ADAPTER_ENV) {
        Ok(v) => {
            let index: usize = v
                .trim()
                .parse()
                .map_err(|_| Error::invalid("environment", ADAPTER_ENV, format!("`{v}` is not an adapter index")))?;
            let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::VULKAN));
            let count = adapters.len();
            if index >= count {
                return Err(Error::NoAdapter(format!(
                    "{ADAPTER_ENV}={index}, but there are {count} Vulkan adapters (0..{count})"
                )));
            }
            adapters.swap_remove(index)
        }
        Err(_) => pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            ..Default::default()
        }))
        .map_err(|e| Error::NoAdapter(format!("{DRIVER_HINT} ({e})")))?,
    };
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("caustica"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| Error::Gpu(format!("cannot open a device on {}: {e}", info.name)))?;
    // wgpu's default for an error outside an error scope is a panic; here it
    // is reported and the call that meets it (a dispatch, a read-back)
    // fails with an error the CLI turns into a message and exit 1, keeping
    // the last checkpoint.
    device.on_uncaptured_error(std::sync::Arc::new(|e| eprintln!("caustica: device error: {e}")));
    let name = info.name.clone();
    device.set_device_lost_callback(move |reason, message| {
        if reason != wgpu::DeviceLostReason::Destroyed {
            eprintln!("caustica: the device {name} was lost ({reason:?}): {message}");
        }
    });
    Ok((adapter, device, queue, info))
}
