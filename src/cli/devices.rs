use gpu_align::gpu::context::adapters;
use gpu_align::gpu::{max_robots, MAX_NARROW_ROBOTS, WORKGROUP};

#[derive(clap::Args)]
pub struct Args {}

pub fn run(_: Args) -> anyhow::Result<()> {
    let all = adapters();
    if all.is_empty() {
        println!("no GPU adapter (WGPU_BACKEND={:?}); on Debian, apt-get install mesa-vulkan-drivers gives lavapipe",
            std::env::var("WGPU_BACKEND").unwrap_or_default());
        return Ok(());
    }
    for (i, a) in all.iter().enumerate() {
        let info = a.get_info();
        let l = a.limits();
        println!(
            "{i}: {} ({:?}, {:?}; driver {} {})",
            info.name, info.backend, info.device_type, info.driver, info.driver_info
        );
        println!(
            "   max storage buffer binding  {} bytes",
            l.max_storage_buffer_binding_size
        );
        println!("   max buffer size             {} bytes", l.max_buffer_size);
        println!(
            "   max workgroups / dimension  {}",
            l.max_compute_workgroups_per_dimension
        );
        println!(
            "   max invocations / workgroup {} (gpu-align uses {WORKGROUP} for N ≤ {MAX_NARROW_ROBOTS}, N up to {} above)",
            l.max_compute_invocations_per_workgroup,
            max_robots(&l)
        );
        println!(
            "   max workgroup storage       {} bytes",
            l.max_compute_workgroup_storage_size
        );
    }
    println!("choose with WGPU_ADAPTER_NAME=<part of the name> and WGPU_BACKEND=vulkan|metal|dx12");
    Ok(())
}
