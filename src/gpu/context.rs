//! Getting a device, apart from the work done on it (wgpu's hello_compute).
//! The adapter follows wgpu's environment variables: WGPU_BACKEND
//! (vulkan, metal, dx12, gl) and WGPU_ADAPTER_NAME (a substring of the name).

use std::sync::{Arc, Mutex};

use crate::error::{Error, Result};

pub struct GpuContext {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// The shaders go to the driver as SPIR-V with every float operation
    /// `NoContraction` (src/gpu/spirv.rs): on Vulkan, which takes SPIR-V
    /// as it is. Elsewhere they go through wgpu's compilation.
    pub exact: bool,
    lost: Arc<Mutex<Option<String>>>,
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

/// Every adapter the environment allows, for `gpu-align devices`.
pub fn adapters() -> Vec<wgpu::Adapter> {
    pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
}

impl GpuContext {
    /// A device on the adapter the environment names (or the default one).
    /// With `exact`, the shaders are compiled so that they compute the CPU
    /// path's floats bit for bit where the adapter takes SPIR-V as it is
    /// (Vulkan); without it, and on other platforms, the driver may fuse
    /// multiply-adds and the paths agree to rounding (docs/EXACTNESS.md).
    pub fn new(exact: bool) -> Result<GpuContext> {
        let instance = instance();
        let adapter = match std::env::var("WGPU_ADAPTER_NAME") {
            Ok(wanted) => {
                let all = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
                let names: Vec<String> = all.iter().map(|a| a.get_info().name).collect();
                all.into_iter()
                    .find(|a| {
                        a.get_info()
                            .name
                            .to_lowercase()
                            .contains(&wanted.to_lowercase())
                    })
                    .ok_or_else(|| {
                        Error::NoAdapter(format!(
                            "none matches WGPU_ADAPTER_NAME={wanted:?} (found: {})",
                            if names.is_empty() {
                                "none".to_owned()
                            } else {
                                names.join(", ")
                            }
                        ))
                    })?
            }
            Err(_) => pollster::block_on(
                instance.request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env()
                        .unwrap_or(wgpu::PowerPreference::HighPerformance),
                    ..Default::default()
                }),
            )
            .map_err(|e| Error::NoAdapter(e.to_string()))?,
        };
        let exact = exact
            && adapter.get_info().backend == wgpu::Backend::Vulkan
            && adapter
                .features()
                .contains(wgpu::Features::PASSTHROUGH_SHADERS);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("gpu-align"),
            required_features: if exact {
                wgpu::Features::PASSTHROUGH_SHADERS
            } else {
                wgpu::Features::empty()
            },
            // Everything the adapter offers: the batch is sized to its limits.
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| Error::NoAdapter(format!("{}: {e}", adapter.get_info().name)))?;

        let lost = Arc::new(Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            *flag.lock().unwrap() = Some(format!("device lost ({reason:?}): {message}"));
        });
        Ok(GpuContext {
            adapter,
            device,
            queue,
            exact,
            lost,
        })
    }

    /// Whether `--backend auto` should use this adapter: a real GPU, or a
    /// software one (lavapipe, slower than the CPU path) named with
    /// WGPU_ADAPTER_NAME.
    pub fn preferred_over_cpu(&self) -> bool {
        std::env::var_os("WGPU_ADAPTER_NAME").is_some()
            || self.adapter.get_info().device_type != wgpu::DeviceType::Cpu
    }

    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
    }

    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// The most robots per group the GPU path takes here (`gpu::max_robots`).
    pub fn max_robots(&self) -> u32 {
        super::max_robots(&self.limits())
    }

    /// An error if the device was lost since it was made.
    pub fn check_lost(&self) -> Result<()> {
        match self.lost.lock().unwrap().clone() {
            Some(message) => Err(Error::Gpu(message)),
            None => Ok(()),
        }
    }

    /// Runs `f` inside validation and out-of-memory error scopes and turns
    /// what they caught (or a lost device) into an error with wgpu's message.
    pub fn checked<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T> {
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let errors = [
            pollster::block_on(validation.pop()),
            pollster::block_on(memory.pop()),
        ];
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(Error::Gpu(format!("{what}: {e}")));
        }
        self.check_lost()?;
        Ok(value)
    }

    /// Waits for the queue, then reads `size` bytes of a MAP_READ buffer.
    pub fn read(&self, buffer: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
        let slice = buffer.slice(..size);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("waiting for the GPU: {e}")))?;
        self.check_lost()?;
        rx.recv()
            .map_err(|_| Error::Gpu("the readback was dropped".into()))?
            .map_err(|e| Error::Gpu(format!("reading back: {e}")))?;
        let bytes = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading back: {e}")))?
            .to_vec();
        buffer.unmap();
        Ok(bytes)
    }
}
