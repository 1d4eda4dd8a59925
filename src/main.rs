//! The `peri` binary.

fn main() {
    // SAFETY: the first thing the process does, before any thread is started.
    unsafe { peri::render::context::prepare_headless_env() };
    std::process::exit(peri::cli::main());
}
