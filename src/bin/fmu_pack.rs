//! Write the FMUs: `fmu_pack <dir with the built .so files> <output dir>`.
//! Used by `scripts/build_fmus.sh` after `cargo build --release`.

use std::path::{Path, PathBuf};

/// Packages one model: (library, output dir) -> written FMU.
type Packager = fn(&Path, &Path) -> Result<PathBuf, String>;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (lib_dir, out_dir) = match args.as_slice() {
        [_, l, o] => (PathBuf::from(l), PathBuf::from(o)),
        _ => {
            eprintln!("usage: fmu_pack <library dir> <output dir>");
            std::process::exit(2);
        }
    };
    let jobs: [(&str, Packager); 2] = [
        (
            "libadaptive_feedforward.so",
            fmi::package::write_fmu::<knuckle::controller::AdaptiveFeedforward>,
        ),
        (
            "libknuckle_cylinder.so",
            fmi::package::write_fmu::<knuckle::plant::KnuckleCylinder>,
        ),
    ];
    let mut failed = false;
    for (lib, write) in jobs {
        match write(&lib_dir.join(lib), &out_dir) {
            Ok(p) => println!("wrote {}", p.display()),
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
