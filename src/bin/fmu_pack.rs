//! Write the FMUs of both models, in both editions:
//! * FMI 2.0: `<out>/<id>.fmu` with `binaries/linux64` (and `binaries/win64`,
//!   `binaries/darwin64`: the universal file of the two macOS dylibs);
//! * FMI 3.0: `<out>/fmi3/<id>.fmu` with `binaries/x86_64-linux` (and `binaries/x86_64-windows`,
//!   `binaries/aarch64-linux`, `binaries/x86_64-darwin`, `binaries/aarch64-darwin`).
//!
//! Both editions pack the same shared libraries (each exports the fmi2 and the fmi3 functions);
//! the packager checks that each one is a binary of its platform (architecture included) and
//! carries the model's GUID. Used by `scripts/build_fmus.sh` after the builds. Run with `--help`
//! for the options.

use fmi::package::{Platform, Source};
use std::path::{Path, PathBuf};

/// Packages one model: (how each platform was tested, binaries, output dir) -> written FMU.
type Packager = fn(fmi::package::Tested, &[(Platform, Source)], &Path) -> Result<PathBuf, String>;

/// The [`Packager`] of each edition of `M`.
fn fmi2<M: fmi::Model>(
    t: fmi::package::Tested,
    bins: &[(Platform, Source)],
    out: &Path,
) -> Result<PathBuf, String> {
    fmi::package::write_fmu_for::<M, Source>(t, bins, out)
}
fn fmi3<M: fmi::Model>(
    t: fmi::package::Tested,
    bins: &[(Platform, Source)],
    out: &Path,
) -> Result<PathBuf, String> {
    fmi::package::write_fmu3_for::<M, Source>(t, bins, out)
}

/// How this project tested the binaries of each platform: the "tested" column of the FMUs'
/// documentation pages (docs/src/platforms.md says the same at length).
fn tested(platform: Platform) -> &'static str {
    match platform {
        Platform::Linux64 | Platform::X86_64Linux => {
            "run natively (Debian 12, glibc 2.36: the Rust C-ABI tests, fmpy, valgrind, the C \
             masters) and on an older glibc (Debian 11, glibc 2.31, in a chroot: the C \
             masters' closed loop, bitwise equal to the native run)"
        }
        Platform::Win64 | Platform::X86_64Windows => {
            "run under Wine 8 (the C masters' closed loop against x86_64-linux); not on a \
             Windows machine"
        }
        Platform::Aarch64Linux => {
            "run under qemu-aarch64, with glibc 2.36 (Debian 12) and glibc 2.31 (Debian 11, \
             chroot): the C masters' closed loop, bitwise equal to x86_64-linux; not on an \
             ARM machine"
        }
        Platform::Darwin64 | Platform::X86_64Darwin | Platform::Aarch64Darwin => {
            "built and checked, not run: architecture, deployment target, exports, linked \
             libraries and the code signature are checked from the bytes; no macOS machine \
             was available"
        }
    }
}

const USAGE: &str = "\
usage: fmu_pack --linux <dir> [--windows <dir>] [--aarch64 <dir>]
                [--macos-x86_64 <dir> --macos-aarch64 <dir>] [--out <dir>]

Writes <out>/<id>.fmu (FMI 2.0: linux64, win64, darwin64) and <out>/fmi3/<id>.fmu (FMI 3.0:
x86_64-linux, x86_64-windows, aarch64-linux, x86_64-darwin, aarch64-darwin) for
AdaptiveFeedforward and KnuckleCylinder.

  --linux <dir>          x86_64 Linux build: holds lib<crate>.so (required; e.g. target/release)
  --windows <dir>        x86_64 Windows build: holds <crate>.dll (adds win64 / x86_64-windows)
  --aarch64 <dir>        aarch64 Linux build: holds lib<crate>.so (adds aarch64-linux to FMI 3.0)
  --macos-x86_64 <dir>   x86_64 macOS build: holds lib<crate>.dylib (adds x86_64-darwin)
  --macos-aarch64 <dir>  arm64 macOS build: holds lib<crate>.dylib (adds aarch64-darwin); with
                         both macOS builds, FMI 2.0 gets darwin64, the universal file of the two
  --out <dir>            output directory (default target/fmu)
  -h, --help       this message

The old form `fmu_pack <linux dir> <out dir> [<windows dir>]` is still accepted.";

#[derive(Default)]
struct Args {
    linux: PathBuf,
    windows: Option<PathBuf>,
    aarch64: Option<PathBuf>,
    mac_x86: Option<PathBuf>,
    mac_arm: Option<PathBuf>,
    out: PathBuf,
}

fn parse(args: &[String]) -> Result<Args, String> {
    if !args.is_empty() && args.iter().all(|a| !a.starts_with('-')) {
        // positional form: <linux dir> <out dir> [<windows dir>]
        return match args {
            [l, o] => Ok(Args {
                linux: l.into(),
                out: o.into(),
                ..Args::default()
            }),
            [l, o, w] => Ok(Args {
                linux: l.into(),
                windows: Some(w.into()),
                out: o.into(),
                ..Args::default()
            }),
            _ => Err(format!(
                "expected 2 or 3 positional arguments, got {}",
                args.len()
            )),
        };
    }
    let (mut linux, mut windows, mut aarch64, mut out) = (None, None, None, None);
    let (mut mac_x86, mut mac_arm) = (None, None);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let slot = match a.as_str() {
            "--linux" => &mut linux,
            "--windows" => &mut windows,
            "--aarch64" => &mut aarch64,
            "--macos-x86_64" => &mut mac_x86,
            "--macos-aarch64" => &mut mac_arm,
            "--out" => &mut out,
            other => return Err(format!("unknown argument {other:?}")),
        };
        let Some(v) = it.next() else {
            return Err(format!("{a} needs a directory"));
        };
        if v.is_empty() || v.starts_with("--") {
            return Err(format!("{a} needs a directory, got {v:?}"));
        }
        if slot.replace(PathBuf::from(v)).is_some() {
            return Err(format!("{a} given twice"));
        }
    }
    if mac_x86.is_some() != mac_arm.is_some() {
        return Err("--macos-x86_64 and --macos-aarch64 go together (darwin64 holds both)".into());
    }
    Ok(Args {
        linux: linux.ok_or("--linux <dir> is required")?,
        windows,
        aarch64,
        mac_x86,
        mac_arm,
        out: out.unwrap_or_else(|| PathBuf::from("target/fmu")),
    })
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}");
        return;
    }
    let args = match parse(&args) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("fmu_pack: {e}\n{USAGE}");
            std::process::exit(2);
        }
    };
    // (crate library name, FMI 2.0 packager, FMI 3.0 packager)
    let jobs: [(&str, Packager, Packager); 2] = [
        (
            "adaptive_feedforward",
            fmi2::<knuckle::controller::AdaptiveFeedforward>,
            fmi3::<knuckle::controller::AdaptiveFeedforward>,
        ),
        (
            "knuckle_cylinder",
            fmi2::<knuckle::plant::KnuckleCylinder>,
            fmi3::<knuckle::plant::KnuckleCylinder>,
        ),
    ];
    let out3 = args.out.join("fmi3");
    let mut failed = false;
    for (lib, write2, write3) in jobs {
        let so = args.linux.join(format!("lib{lib}.so"));
        let dll = args.windows.as_ref().map(|d| d.join(format!("{lib}.dll")));
        let arm = args
            .aarch64
            .as_ref()
            .map(|d| d.join(format!("lib{lib}.so")));
        let mut bins2: Vec<(Platform, Source)> = vec![(Platform::Linux64, Source::File(&so))];
        let mut bins3: Vec<(Platform, Source)> = vec![(Platform::X86_64Linux, Source::File(&so))];
        if let Some(dll) = &dll {
            bins2.push((Platform::Win64, Source::File(dll)));
            bins3.push((Platform::X86_64Windows, Source::File(dll)));
        }
        if let Some(arm) = &arm {
            bins3.push((Platform::Aarch64Linux, Source::File(arm)));
        }
        // macOS: the two dylibs in FMI 3.0, their universal file as darwin64 in FMI 2.0 (made in
        // memory, passed as bytes)
        let dylib = |d: &Option<PathBuf>| d.as_ref().map(|d| d.join(format!("lib{lib}.dylib")));
        let (mac_x86, mac_arm) = (dylib(&args.mac_x86), dylib(&args.mac_arm));
        let mut fat = None;
        if let (Some(x), Some(a)) = (&mac_x86, &mac_arm) {
            match universal(x, a) {
                Ok(f) => fat = Some((format!("{} + {}", x.display(), a.display()), f)),
                Err(e) => {
                    eprintln!("fmu_pack: {e}");
                    failed = true;
                    continue;
                }
            }
            bins3.push((Platform::X86_64Darwin, Source::File(x)));
            bins3.push((Platform::Aarch64Darwin, Source::File(a)));
        }
        if let Some((name, bytes)) = &fat {
            bins2.push((Platform::Darwin64, Source::Bytes { name, bytes }));
        }
        for (write, bins, out) in [(write2, &bins2, &args.out), (write3, &bins3, &out3)] {
            let platforms: Vec<&str> = bins.iter().map(|b| b.0.folder()).collect();
            match write(tested, bins, out) {
                Ok(p) => println!("wrote {} ({})", p.display(), platforms.join(", ")),
                Err(e) => {
                    eprintln!("fmu_pack: {e}");
                    failed = true;
                }
            }
        }
    }
    if failed {
        std::process::exit(1);
    }
}

/// The universal (x86_64 + arm64) file of two macOS dylibs.
fn universal(x86: &Path, arm: &Path) -> Result<Vec<u8>, String> {
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    fmi::package::universal_macho(&[&read(x86)?, &read(arm)?])
        .map_err(|e| format!("{} + {}: {e}", x86.display(), arm.display()))
}
