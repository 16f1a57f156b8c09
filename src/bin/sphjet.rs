//! The `sphjet` command-line runner; everything lives in `sphjet::cli`.
fn main() {
    std::process::exit(sphjet::cli::main(std::env::args().collect()).code);
}
