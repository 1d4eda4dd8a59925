//! The `peri` binary.

fn main() {
    std::process::exit(peri::cli::main());
}
