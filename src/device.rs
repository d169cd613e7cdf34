//! A headless wgpu device for the CLI and the tests (the library itself
//! takes any `&Device, &Queue`).

use crate::error::{Error, Result};

/// Where to get a software Vulkan driver when none is installed.
pub const DRIVER_HINT: &str = "no Vulkan adapter found: install a Vulkan driver, e.g. Mesa's \
software rasteriser lavapipe with `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu)";

/// Opens the first Vulkan adapter (a GPU if present, else lavapipe) and a
/// device with the adapter's own limits, so large scenes get the largest
/// storage bindings the driver allows.
pub fn create_device() -> Result<(wgpu::Device, wgpu::Queue, wgpu::AdapterInfo)> {
    // Vulkan loader chatter about XDG_RUNTIME_DIR is harmless but noisy.
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::VULKAN;
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        force_fallback_adapter: false,
        compatible_surface: None,
        ..Default::default()
    }))
    .map_err(|e| Error::NoAdapter(format!("{DRIVER_HINT} ({e})")))?;
    let info = adapter.get_info();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("caustica"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .map_err(|e| Error::Gpu(format!("cannot open a device on {}: {e}", info.name)))?;
    Ok((device, queue, info))
}
