//! The packager with more than one platform: `binaries/linux64/<id>.so` and
//! `binaries/win64/<id>.dll` beside the same modelDescription.xml (FMI 2.0), and
//! `binaries/x86_64-linux`, `binaries/x86_64-windows`, `binaries/aarch64-linux` (FMI 3.0), each
//! binary checked for the model's GUID and for the format and architecture of its platform. Fake binaries stand in for the real ones
//! (the real FMUs are checked by tests/wine/run.py and tests/python/test_platforms.py).

use fmi::package::{write_fmu3_for, write_fmu_for, Platform};
use knuckle::controller::AdaptiveFeedforward as Ctrl;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fmu-platforms-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A fake binary: a minimal header of `kind` ("elf-x86_64", "elf-aarch64", "elf32-x86",
/// "pe-x86_64", "pe-i386") followed by text carrying `guid`.
fn fake(dir: &Path, file: &str, kind: &str, guid: &str) -> PathBuf {
    let mut b: Vec<u8> = Vec::new();
    let elf = |class: u8, machine: u16| {
        let mut h = vec![0u8; 64];
        h[..4].copy_from_slice(b"\x7fELF");
        h[4] = class; // ELFCLASS64 = 2
        h[5] = 1; // little endian
        h[6] = 1;
        h[16] = 3; // ET_DYN
        h[18..20].copy_from_slice(&machine.to_le_bytes());
        h
    };
    let pe = |machine: u16| {
        let mut h = vec![0u8; 0x80];
        h[..2].copy_from_slice(b"MZ");
        h[0x3C..0x40].copy_from_slice(&0x40u32.to_le_bytes());
        h[0x40..0x44].copy_from_slice(b"PE\0\0");
        h[0x44..0x46].copy_from_slice(&machine.to_le_bytes());
        h
    };
    let macho = |cpu: u32| {
        let mut h = vec![0u8; 32];
        h[..4].copy_from_slice(&0xFEED_FACFu32.to_le_bytes());
        h[4..8].copy_from_slice(&cpu.to_le_bytes());
        h[12..16].copy_from_slice(&6u32.to_le_bytes()); // MH_DYLIB, no load commands
        h
    };
    b.extend(match kind {
        "macho-x86_64" => macho(0x0100_0007),
        "macho-arm64" => macho(0x0100_000C),
        "elf-x86_64" => elf(2, 0x3E),
        "elf-aarch64" => elf(2, 0xB7),
        "elf32-x86" => elf(1, 0x03),
        "pe-x86_64" => pe(0x8664),
        "pe-i386" => pe(0x14C),
        _ => panic!("unknown fake kind {kind}"),
    });
    b.extend(format!(" fake binary carrying {guid} inside").bytes());
    let p = dir.join(file);
    std::fs::write(&p, b).unwrap();
    p
}

fn entries(fmu: &Path) -> Vec<String> {
    let z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    z.file_names().map(str::to_string).collect::<Vec<_>>()
}

#[test]
fn both_platforms_in_a_fixed_order_with_the_same_description() {
    let dir = scratch("both");
    let guid = fmi::guid::<Ctrl>().unwrap();
    let so = fake(&dir, "libc.so", "elf-x86_64", &guid);
    let dll = fake(&dir, "c.dll", "pe-x86_64", &guid);
    let a = write_fmu_for::<Ctrl, _>(
        untested,
        &[(Platform::Linux64, &so), (Platform::Win64, &dll)],
        &dir.join("a"),
    )
    .unwrap();
    // the order given does not matter
    let b = write_fmu_for::<Ctrl, _>(
        untested,
        &[(Platform::Win64, &dll), (Platform::Linux64, &so)],
        &dir.join("b"),
    )
    .unwrap();
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(
        entries(&a),
        [
            "modelDescription.xml",
            "binaries/linux64/AdaptiveFeedforward.so",
            "binaries/win64/AdaptiveFeedforward.dll",
            "documentation/index.html"
        ]
    );
    let mut z = zip::ZipArchive::new(std::fs::File::open(&a).unwrap()).unwrap();
    let mut dll_in_fmu = Vec::new();
    std::io::Read::read_to_end(
        &mut z.by_name("binaries/win64/AdaptiveFeedforward.dll").unwrap(),
        &mut dll_in_fmu,
    )
    .unwrap();
    assert_eq!(dll_in_fmu, std::fs::read(&dll).unwrap());
    // linux64 only, as before: no win64 entry
    let c = fmi::package::write_fmu::<Ctrl>(untested, &so, &dir.join("c")).unwrap();
    assert_eq!(entries(&c).len(), 3);
    assert!(!entries(&c).iter().any(|n| n.contains("win64")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_binary_is_checked() {
    let dir = scratch("checks");
    let guid = fmi::guid::<Ctrl>().unwrap();
    let so = fake(&dir, "libc.so", "elf-x86_64", &guid);
    let dll = fake(&dir, "c.dll", "pe-x86_64", &guid);
    let out = dir.join("out");
    let err =
        |bins: &[(Platform, &Path)]| write_fmu_for::<Ctrl, _>(untested, bins, &out).unwrap_err();

    // a DLL built from other declarations
    let stale = fake(
        &dir,
        "stale.dll",
        "pe-x86_64",
        "{00000000-0000-0000-0000-000000000000}",
    );
    let e = err(&[(Platform::Linux64, &so), (Platform::Win64, &stale)]);
    assert!(
        e.contains("stale.dll") && e.contains("does not contain GUID"),
        "{e}"
    );
    // binaries swapped between the platforms
    let e = err(&[(Platform::Linux64, &dll), (Platform::Win64, &so)]);
    assert!(e.contains("is not a linux64 binary"), "{e}");
    let e = err(&[(Platform::Win64, &so)]);
    assert!(e.contains("is not a win64 binary"), "{e}");
    // the right format but the wrong architecture
    let arm = fake(&dir, "libarm.so", "elf-aarch64", &guid);
    let e = err(&[(Platform::Linux64, &arm)]);
    assert!(
        e.contains("is not a linux64 binary") && e.contains("0xB7 (AArch64), not x86-64"),
        "{e}"
    );
    let i386 = fake(&dir, "i386.dll", "pe-i386", &guid);
    let e = err(&[(Platform::Linux64, &so), (Platform::Win64, &i386)]);
    assert!(e.contains("PE machine 0x14C, not x86-64"), "{e}");
    // an FMI 3.0 platform folder in a 2.0 FMU
    let e = err(&[(Platform::X86_64Linux, &so)]);
    assert!(
        e.contains("x86_64-linux is an FMI 3.0 platform folder"),
        "{e}"
    );
    // one platform twice, or none
    let e = err(&[(Platform::Win64, &dll), (Platform::Win64, &dll)]);
    assert!(e.contains("two binaries for win64"), "{e}");
    let e = err(&[]);
    assert!(e.contains("no binary"), "{e}");
    assert!(!out.join("AdaptiveFeedforward.fmu").exists());
    std::fs::remove_dir_all(&dir).ok();
}

fn read_entry(fmu: &Path, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut out = Vec::new();
    std::io::Read::read_to_end(&mut z.by_name(name).unwrap(), &mut out).unwrap();
    out
}

#[test]
fn fmi3_layout_three_platforms_in_a_fixed_order() {
    let dir = scratch("fmi3");
    let guid = fmi::guid::<Ctrl>().unwrap();
    let so = fake(&dir, "libc.so", "elf-x86_64", &guid);
    let dll = fake(&dir, "c.dll", "pe-x86_64", &guid);
    let arm = fake(&dir, "libarm.so", "elf-aarch64", &guid);
    let a = write_fmu3_for::<Ctrl, _>(
        untested,
        &[
            (Platform::X86_64Linux, &so),
            (Platform::X86_64Windows, &dll),
            (Platform::Aarch64Linux, &arm),
        ],
        &dir.join("a"),
    )
    .unwrap();
    let b = write_fmu3_for::<Ctrl, _>(
        untested,
        &[
            (Platform::Aarch64Linux, &arm),
            (Platform::X86_64Linux, &so),
            (Platform::X86_64Windows, &dll),
        ],
        &dir.join("b"),
    )
    .unwrap();
    // reproducible, whatever the order given
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(
        entries(&a),
        [
            "modelDescription.xml",
            "binaries/x86_64-linux/AdaptiveFeedforward.so",
            "binaries/x86_64-windows/AdaptiveFeedforward.dll",
            "binaries/aarch64-linux/AdaptiveFeedforward.so",
            "documentation/index.html"
        ]
    );
    assert_eq!(
        read_entry(&a, "binaries/aarch64-linux/AdaptiveFeedforward.so"),
        std::fs::read(&arm).unwrap()
    );
    // the 3.0 description, with the 2.0 GUID as instantiation token
    let xml = String::from_utf8(read_entry(&a, "modelDescription.xml")).unwrap();
    let (want, token) = fmi::describe3::<Ctrl>().unwrap();
    assert_eq!(xml, want);
    assert_eq!(token, guid);
    assert!(xml.contains(&format!("instantiationToken=\"{guid}\"")));
    assert!(xml.contains("fmiVersion=\"3.0\""));
    // the 3.0 documentation page names the version and the three platforms
    let html = String::from_utf8(read_entry(&a, "documentation/index.html")).unwrap();
    assert!(
        html.contains("<tr><th>FMI version</th><td>3.0</td></tr>"),
        "{html}"
    );
    for p in [
        "x86_64-linux (<code>binaries/x86_64-linux/AdaptiveFeedforward.so</code>)",
        "x86_64-windows (<code>binaries/x86_64-windows/AdaptiveFeedforward.dll</code>)",
        "aarch64-linux (<code>binaries/aarch64-linux/AdaptiveFeedforward.so</code>)",
    ] {
        assert!(html.contains(p), "{p} not on the page");
    }
    assert!(html.contains(&format!(
        "<tr><th>instantiation token</th><td><code>{guid}</code>"
    )));
    // x86_64-linux only: no other platform entry, none claimed on the page
    let c = write_fmu3_for::<Ctrl, _>(untested, &[(Platform::X86_64Linux, &so)], &dir.join("c"))
        .unwrap();
    assert_eq!(entries(&c).len(), 3);
    let html = String::from_utf8(read_entry(&c, "documentation/index.html")).unwrap();
    assert!(!html.contains("aarch64") && !html.contains("windows"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn fmi3_refuses_a_binary_of_the_wrong_architecture_or_version() {
    let dir = scratch("fmi3-checks");
    let guid = fmi::guid::<Ctrl>().unwrap();
    let so = fake(&dir, "libc.so", "elf-x86_64", &guid);
    let dll = fake(&dir, "c.dll", "pe-x86_64", &guid);
    let arm = fake(&dir, "libarm.so", "elf-aarch64", &guid);
    let out = dir.join("out");
    let err =
        |bins: &[(Platform, &Path)]| write_fmu3_for::<Ctrl, _>(untested, bins, &out).unwrap_err();

    // an x86-64 library given for aarch64-linux, and the other way round
    let e = err(&[(Platform::X86_64Linux, &so), (Platform::Aarch64Linux, &so)]);
    assert!(
        e.contains("is not a aarch64-linux binary")
            && e.contains("ELF machine 0x3E (x86-64), not AArch64 (0xB7)"),
        "{e}"
    );
    let e = err(&[(Platform::X86_64Linux, &arm)]);
    assert!(
        e.contains("is not a x86_64-linux binary")
            && e.contains("ELF machine 0xB7 (AArch64), not x86-64 (0x3E)"),
        "{e}"
    );
    // a 32-bit ELF, a DLL as a Linux library, a Linux library as a DLL, a 32-bit DLL
    let elf32 = fake(&dir, "lib32.so", "elf32-x86", &guid);
    let e = err(&[(Platform::X86_64Linux, &elf32)]);
    assert!(e.contains("not a 64-bit little-endian ELF file"), "{e}");
    let e = err(&[(Platform::Aarch64Linux, &dll)]);
    assert!(
        e.contains("is not a aarch64-linux binary: not an ELF file"),
        "{e}"
    );
    let e = err(&[(Platform::X86_64Windows, &so)]);
    assert!(
        e.contains("is not a x86_64-windows binary: not a PE file"),
        "{e}"
    );
    let i386 = fake(&dir, "i386.dll", "pe-i386", &guid);
    let e = err(&[(Platform::X86_64Windows, &i386)]);
    assert!(e.contains("PE machine 0x14C, not x86-64 (0x8664)"), "{e}");
    // built from other declarations
    let stale = fake(
        &dir,
        "libstale.so",
        "elf-aarch64",
        "{00000000-0000-0000-0000-000000000000}",
    );
    let e = err(&[
        (Platform::X86_64Linux, &so),
        (Platform::Aarch64Linux, &stale),
    ]);
    assert!(
        e.contains("libstale.so") && e.contains("does not contain GUID"),
        "{e}"
    );
    // FMI 2.0 folders in a 3.0 FMU; one platform twice; none
    let e = err(&[(Platform::Linux64, &so)]);
    assert!(e.contains("linux64 is an FMI 2.0 platform folder"), "{e}");
    let e = err(&[(Platform::X86_64Linux, &so), (Platform::Win64, &dll)]);
    assert!(e.contains("win64 is an FMI 2.0 platform folder"), "{e}");
    let e = err(&[
        (Platform::Aarch64Linux, &arm),
        (Platform::Aarch64Linux, &arm),
    ]);
    assert!(e.contains("two binaries for aarch64-linux"), "{e}");
    let e = err(&[]);
    assert!(e.contains("no binary"), "{e}");
    assert!(!out.join("AdaptiveFeedforward.fmu").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn macos_dylibs_and_the_universal_darwin64_file() {
    let dir = scratch("macos");
    let guid = fmi::guid::<Ctrl>().unwrap();
    let so = fake(&dir, "libc.so", "elf-x86_64", &guid);
    let x86 = fake(&dir, "x86.dylib", "macho-x86_64", &guid);
    let arm = fake(&dir, "arm.dylib", "macho-arm64", &guid);
    let (xb, ab) = (std::fs::read(&x86).unwrap(), std::fs::read(&arm).unwrap());
    let fat = fmi::package::universal_macho(&[&xb, &ab]).unwrap();
    // fat header: magic, 2 slices, each (cputype, subtype, offset, size, align 2^14)
    let be = |at: usize| u32::from_be_bytes(fat[at..at + 4].try_into().unwrap());
    assert_eq!((be(0), be(4)), (0xCAFE_BABE, 2));
    assert_eq!(
        (be(8), be(16), be(20), be(24)),
        (0x0100_0007, 16384, xb.len() as u32, 14)
    );
    assert_eq!(
        (be(28), be(36), be(40)),
        (0x0100_000C, 32768, ab.len() as u32)
    );
    assert_eq!(&fat[16384..16384 + xb.len()], &xb[..]);
    assert_eq!(&fat[32768..], &ab[..]);
    let universal = dir.join("universal.dylib");
    std::fs::write(&universal, &fat).unwrap();

    let a = write_fmu3_for::<Ctrl, _>(
        untested,
        &[
            (Platform::Aarch64Darwin, &arm),
            (Platform::X86_64Linux, &so),
            (Platform::X86_64Darwin, &x86),
        ],
        &dir.join("a"),
    )
    .unwrap();
    assert_eq!(
        entries(&a),
        [
            "modelDescription.xml",
            "binaries/x86_64-linux/AdaptiveFeedforward.so",
            "binaries/x86_64-darwin/AdaptiveFeedforward.dylib",
            "binaries/aarch64-darwin/AdaptiveFeedforward.dylib",
            "documentation/index.html"
        ]
    );
    // the packager's words on how each platform was tested go into the page's table
    let b = write_fmu_for::<Ctrl, _>(
        |p| match p {
            Platform::Darwin64 => "built and checked, not run",
            _ => "",
        },
        &[(Platform::Linux64, &so), (Platform::Darwin64, &universal)],
        &dir.join("b"),
    )
    .unwrap();
    assert_eq!(
        read_entry(&b, "binaries/darwin64/AdaptiveFeedforward.dylib"),
        fat
    );
    // the same from bytes in memory (how fmu_pack passes the universal file: no scratch file)
    let c = write_fmu_for::<Ctrl, _>(
        untested,
        &[
            (Platform::Linux64, fmi::package::Source::File(&so)),
            (
                Platform::Darwin64,
                fmi::package::Source::Bytes {
                    name: "the universal file",
                    bytes: &fat,
                },
            ),
        ],
        &dir.join("c"),
    )
    .unwrap();
    assert_eq!(
        read_entry(&c, "binaries/darwin64/AdaptiveFeedforward.dylib"),
        fat
    );
    let e = write_fmu_for::<Ctrl, _>(
        untested,
        &[(
            Platform::Darwin64,
            fmi::package::Source::Bytes {
                name: "the universal file",
                bytes: b"not a dylib",
            },
        )],
        &dir.join("d"),
    )
    .unwrap_err();
    assert!(
        e.starts_with("the universal file does not contain GUID"),
        "{e}"
    );
    // the page's platform table names each binary as read from its bytes
    let html = String::from_utf8(read_entry(&b, "documentation/index.html")).unwrap();
    assert!(
        html.contains(
            "<tr><td><code>binaries/darwin64</code></td><td>universal Mach-O dylib: \
         x86_64 (macOS ? or newer) and arm64 (macOS ? or newer); ad-hoc signed</td>\
         <td>built and checked, not run"
        ),
        "{html}"
    );

    let out = dir.join("out");
    let e =
        write_fmu3_for::<Ctrl, _>(untested, &[(Platform::X86_64Darwin, &arm)], &out).unwrap_err();
    assert!(
        e.contains("Mach-O architectures [\"arm64\"], not [\"x86_64\"]"),
        "{e}"
    );
    let e =
        write_fmu3_for::<Ctrl, _>(untested, &[(Platform::Aarch64Darwin, &so)], &out).unwrap_err();
    assert!(
        e.contains("is not a aarch64-darwin binary: not a Mach-O file"),
        "{e}"
    );
    // darwin64 must be universal: a thin dylib is refused
    let e = write_fmu_for::<Ctrl, _>(untested, &[(Platform::Darwin64, &x86)], &out).unwrap_err();
    assert!(e.contains("not [\"x86_64\", \"arm64\"]"), "{e}");
    let e =
        write_fmu_for::<Ctrl, _>(untested, &[(Platform::X86_64Darwin, &x86)], &out).unwrap_err();
    assert!(
        e.contains("x86_64-darwin is an FMI 3.0 platform folder"),
        "{e}"
    );
    // a universal file of a non-Mach-O slice
    assert!(fmi::package::universal_macho(&[&xb, b"not a dylib"]).is_err());
    std::fs::remove_dir_all(&dir).ok();
}

/// The packager's words on how a platform was tested: none here.
fn untested(_: fmi::package::Platform) -> &'static str {
    ""
}
