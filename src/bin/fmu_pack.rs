//! Write the FMUs: `fmu_pack <linux64 library dir> <output dir> [<win64 library dir>]`.
//! Used by `scripts/build_fmus.sh` after `cargo build --release` (and the win64 cross build).
//! The linux64 dir holds `lib<name>.so`, the win64 dir `<name>.dll`. Each FMU gets one binary
//! per given dir; the packager checks that each one carries the model's GUID.

use fmi::package::Platform;
use std::path::{Path, PathBuf};

/// Packages one model: (binaries, output dir) -> written FMU.
type Packager = fn(&[(Platform, &Path)], &Path) -> Result<PathBuf, String>;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (linux_dir, out_dir, win_dir) = match args.as_slice() {
        [_, l, o] => (PathBuf::from(l), PathBuf::from(o), None),
        [_, l, o, w] => (PathBuf::from(l), PathBuf::from(o), Some(PathBuf::from(w))),
        _ => {
            eprintln!("usage: fmu_pack <linux64 library dir> <output dir> [<win64 library dir>]");
            std::process::exit(2);
        }
    };
    // (crate library name, packager)
    let jobs: [(&str, Packager); 2] = [
        (
            "adaptive_feedforward",
            fmi::package::write_fmu_for::<knuckle::controller::AdaptiveFeedforward>,
        ),
        (
            "knuckle_cylinder",
            fmi::package::write_fmu_for::<knuckle::plant::KnuckleCylinder>,
        ),
    ];
    let mut failed = false;
    for (lib, write) in jobs {
        let so = linux_dir.join(format!("lib{lib}.so"));
        let dll = win_dir.as_ref().map(|d| d.join(format!("{lib}.dll")));
        let mut bins: Vec<(Platform, &Path)> = vec![(Platform::Linux64, &so)];
        if let Some(dll) = &dll {
            bins.push((Platform::Win64, dll));
        }
        let platforms: Vec<&str> = bins.iter().map(|b| b.0.folder()).collect();
        match write(&bins, &out_dir) {
            Ok(p) => println!("wrote {} ({})", p.display(), platforms.join(", ")),
            Err(e) => {
                eprintln!("fmu_pack: {e}");
                failed = true;
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
}
