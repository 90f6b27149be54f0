//! The packager with more than one platform: `binaries/linux64/<id>.so` and
//! `binaries/win64/<id>.dll` beside the same modelDescription.xml, each binary checked for the
//! model's GUID and for the format of its platform. Fake binaries stand in for the real ones
//! (the real FMUs are checked by tests/wine/run.py and tests/python/test_platforms.py).

use fmi::package::{write_fmu_for, Platform};
use knuckle::controller::AdaptiveFeedforward as Ctrl;
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fmu-platforms-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fake(dir: &Path, file: &str, magic: &str, guid: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, format!("{magic} fake binary carrying {guid} inside")).unwrap();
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
    let so = fake(&dir, "libc.so", "\x7fELF", &guid);
    let dll = fake(&dir, "c.dll", "MZ", &guid);
    let a = write_fmu_for::<Ctrl>(
        &[(Platform::Linux64, &so), (Platform::Win64, &dll)],
        &dir.join("a"),
    )
    .unwrap();
    // the order given does not matter
    let b = write_fmu_for::<Ctrl>(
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
    let c = fmi::package::write_fmu::<Ctrl>(&so, &dir.join("c")).unwrap();
    assert_eq!(entries(&c).len(), 3);
    assert!(!entries(&c).iter().any(|n| n.contains("win64")));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_binary_is_checked() {
    let dir = scratch("checks");
    let guid = fmi::guid::<Ctrl>().unwrap();
    let so = fake(&dir, "libc.so", "\x7fELF", &guid);
    let dll = fake(&dir, "c.dll", "MZ", &guid);
    let out = dir.join("out");
    let err = |bins: &[(Platform, &Path)]| write_fmu_for::<Ctrl>(bins, &out).unwrap_err();

    // a DLL built from other declarations
    let stale = fake(
        &dir,
        "stale.dll",
        "MZ",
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
    // one platform twice, or none
    let e = err(&[(Platform::Win64, &dll), (Platform::Win64, &dll)]);
    assert!(e.contains("two binaries for win64"), "{e}");
    let e = err(&[]);
    assert!(e.contains("no binary"), "{e}");
    assert!(!out.join("AdaptiveFeedforward.fmu").exists());
    std::fs::remove_dir_all(&dir).ok();
}
