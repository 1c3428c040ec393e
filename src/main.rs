//! `gpu-align`: parses the command line, runs it, maps errors to exit codes
//! (2: bad input or an unusable device, 1: anything else).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    quiet_headless_vulkan();
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("gpu-align: {e:#}");
            ExitCode::from(cli::exit_code(&e))
        }
    }
}

/// Mesa's device-select layer (an implicit Vulkan layer) connects to a
/// Wayland display to rank GPUs and, on a headless machine with no
/// XDG_RUNTIME_DIR, prints "error: XDG_RUNTIME_DIR is invalid" twice for
/// a run that then succeeds. With no display there is nothing for it to
/// rank by, so it is switched off unless the user asked for its choice
/// (MESA_VK_DEVICE_SELECT). wgpu picks the adapter either way.
fn quiet_headless_vulkan() {
    let headless = std::env::var_os("XDG_RUNTIME_DIR").is_none();
    let asked = std::env::var_os("MESA_VK_DEVICE_SELECT").is_some()
        || std::env::var_os("NODEVICE_SELECT").is_some();
    if headless && !asked {
        // Before any other thread exists, so nothing reads the environment meanwhile.
        std::env::set_var("NODEVICE_SELECT", "1");
    }
}
