//! Packaging: write `<modelIdentifier>.fmu` from the shared libraries built for it and the model
//! description derived from the same declarations the binaries were built with.
//!
//! Layout: `modelDescription.xml` at the ZIP root, one binary per platform
//! (FMI 2.0: `binaries/linux64/<modelIdentifier>.so`, `binaries/win64/<modelIdentifier>.dll`;
//! FMI 3.0: `binaries/x86_64-linux/<id>.so`, `binaries/x86_64-windows/<id>.dll`,
//! `binaries/aarch64-linux/<id>.so`; macOS: `binaries/darwin64/<id>.dylib` in 2.0, a universal
//! file of the two `binaries/x86_64-darwin` and `binaries/aarch64-darwin` dylibs of 3.0),
//! `documentation/index.html`. Both editions pack the same
//! binaries (they export the fmi2 and the fmi3 functions). Entries have a fixed order, a fixed
//! time stamp (1980-01-01) and fixed permissions, so the same sources give the same bytes.

use crate::model::Model;
use std::io::Write;
use std::path::{Path, PathBuf};

/// A platform folder under `binaries/`: the FMI 2.0 ones (FMI 2.0 §2.4, "linux64", "win64")
/// and the FMI 3.0 platform tuples ("x86_64-linux", "x86_64-windows", "aarch64-linux"). An FMU
/// of one version takes only the folders of its version.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    /// FMI 2.0, x86_64 Linux: an ELF shared object, `binaries/linux64/<id>.so`.
    Linux64,
    /// FMI 2.0, x86_64 Windows: a PE DLL, `binaries/win64/<id>.dll`.
    Win64,
    /// FMI 3.0, x86_64 Linux: `binaries/x86_64-linux/<id>.so`.
    X86_64Linux,
    /// FMI 3.0, x86_64 Windows: `binaries/x86_64-windows/<id>.dll`.
    X86_64Windows,
    /// FMI 3.0, 64-bit ARM Linux: `binaries/aarch64-linux/<id>.so`.
    Aarch64Linux,
    /// FMI 2.0, macOS: `binaries/darwin64/<id>.dylib`, a universal (fat) Mach-O file with an
    /// x86_64 and an arm64 slice, so that it loads on Intel and on Apple-silicon Macs
    /// ([`universal_macho`] makes it from the two 3.0 dylibs).
    Darwin64,
    /// FMI 3.0, x86_64 macOS: `binaries/x86_64-darwin/<id>.dylib`.
    X86_64Darwin,
    /// FMI 3.0, arm64 macOS: `binaries/aarch64-darwin/<id>.dylib`.
    Aarch64Darwin,
}

/// ELF `e_machine` of x86-64.
const EM_X86_64: u16 = 0x3E;
/// ELF `e_machine` of AArch64.
const EM_AARCH64: u16 = 0xB7;
/// PE `Machine` of x86-64.
const PE_AMD64: u16 = 0x8664;
/// Mach-O `cputype` of x86_64 and arm64 (CPU_ARCH_ABI64 | CPU_TYPE_X86 / CPU_TYPE_ARM).
const CPU_X86_64: u32 = 0x0100_0007;
const CPU_ARM64: u32 = 0x0100_000C;
/// Magic numbers of a 64-bit little-endian Mach-O file and of a fat (universal) one.
const MH_MAGIC_64: u32 = 0xFEED_FACF;
const FAT_MAGIC: u32 = 0xCAFE_BABE;
/// Slices of a universal file start at multiples of 16 KiB (the arm64 page size).
const FAT_ALIGN_LOG2: u32 = 14;

fn u32_le(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|x| u32::from_le_bytes([x[0], x[1], x[2], x[3]]))
}

fn u32_be(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|x| u32::from_be_bytes([x[0], x[1], x[2], x[3]]))
}

fn u64_le(b: &[u8], at: usize) -> Option<u64> {
    b.get(at..at + 8)
        .map(|x| u64::from_le_bytes(x.try_into().expect("8 bytes")))
}

fn cpu_name(cpu: u32) -> &'static str {
    match cpu {
        CPU_X86_64 => "x86_64",
        CPU_ARM64 => "arm64",
        _ => "unknown CPU",
    }
}

/// The slices of a Mach-O file as (cputype, bytes): one for a thin 64-bit file, one per
/// architecture for a universal one.
fn macho_slices(bytes: &[u8]) -> Result<Vec<(u32, &[u8])>, String> {
    if u32_le(bytes, 0) == Some(MH_MAGIC_64) {
        let cpu = u32_le(bytes, 4).ok_or("truncated Mach-O header")?;
        return Ok(vec![(cpu, bytes)]);
    }
    if u32_be(bytes, 0) != Some(FAT_MAGIC) {
        return Err("not a Mach-O file".into());
    }
    let n = u32_be(bytes, 4).ok_or("truncated fat header")? as usize;
    (0..n)
        .map(|i| {
            let at = 8 + 20 * i;
            let field = |k: usize| u32_be(bytes, at + 4 * k).ok_or("truncated fat header");
            let (cpu, off, size) = (field(0)?, field(2)? as usize, field(3)? as usize);
            let slice = bytes
                .get(off..off + size)
                .ok_or("fat slice out of the file")?;
            if u32_le(slice, 0) != Some(MH_MAGIC_64) || u32_le(slice, 4) != Some(cpu) {
                return Err(format!(
                    "the {} slice is not a 64-bit Mach-O file",
                    cpu_name(cpu)
                ));
            }
            Ok((cpu, slice))
        })
        .collect()
}

/// The deployment target of a thin Mach-O slice: LC_BUILD_VERSION's minos (or
/// LC_VERSION_MIN_MACOSX), as "11.0".
fn macho_minos(slice: &[u8]) -> Option<String> {
    let ncmds = u32_le(slice, 16)?;
    let mut at = 32;
    for _ in 0..ncmds {
        let (cmd, size) = (u32_le(slice, at)?, u32_le(slice, at + 4)? as usize);
        let v = match cmd {
            0x32 => u32_le(slice, at + 12)?, // LC_BUILD_VERSION: platform, minos
            0x24 => u32_le(slice, at + 8)?,  // LC_VERSION_MIN_MACOSX: version
            _ => {
                at += size.max(8);
                continue;
            }
        };
        let patch = v & 0xFF;
        let mut s = format!("{}.{}", v >> 16, (v >> 8) & 0xFF);
        if patch != 0 {
            s.push_str(&format!(".{patch}"));
        }
        return Some(s);
    }
    None
}

/// The newest `GLIBC_x.y` symbol version an ELF file requires (its `.gnu.version_r`): the
/// oldest glibc that loads it. None when it requires no glibc version (or is not an ELF file).
fn elf_glibc_floor(b: &[u8]) -> Option<(u32, u32)> {
    let shoff = u64_le(b, 0x28)? as usize;
    let shentsize = u16_le(b, 0x3A)? as usize;
    let shnum = u16_le(b, 0x3C)? as usize;
    let sec = |i: usize| {
        let at = shoff + i * shentsize;
        Some((
            u32_le(b, at + 4)?,
            u64_le(b, at + 24)? as usize,
            u32_le(b, at + 40)? as usize,
            u32_le(b, at + 44)?,
        ))
    };
    let cstr = |at: usize| {
        let end = at + b.get(at..)?.iter().position(|&c| c == 0)?;
        std::str::from_utf8(&b[at..end]).ok()
    };
    let mut best = None;
    for i in 0..shnum {
        let (typ, off, link, count) = sec(i)?;
        if typ != 0x6FFF_FFFE {
            continue; // SHT_GNU_verneed
        }
        let strtab = sec(link)?.1;
        let mut p = off;
        for _ in 0..count {
            let (cnt, aux, next) = (u16_le(b, p + 2)?, u32_le(b, p + 8)?, u32_le(b, p + 12)?);
            let mut a = p + aux as usize;
            for _ in 0..cnt {
                let name = cstr(strtab + u32_le(b, a + 8)? as usize)?;
                if let Some((x, y)) = name.strip_prefix("GLIBC_").and_then(|v| v.split_once('.')) {
                    let y = y.split('.').next().unwrap_or(y);
                    if let (Ok(x), Ok(y)) = (x.parse(), y.parse()) {
                        best = best.max(Some((x, y)));
                    }
                }
                a += u32_le(b, a + 12)? as usize;
            }
            p += next as usize;
        }
    }
    best
}

/// A universal (fat) Mach-O file of the thin 64-bit `slices`, in the order given, each at a
/// 16 KiB boundary: what `lipo -create` writes. The slices are copied byte for byte, so each
/// keeps its code signature.
pub fn universal_macho(slices: &[&[u8]]) -> Result<Vec<u8>, String> {
    let align = 1usize << FAT_ALIGN_LOG2;
    let mut header = Vec::new();
    header.extend(FAT_MAGIC.to_be_bytes());
    header.extend((slices.len() as u32).to_be_bytes());
    let mut body: Vec<u8> = Vec::new();
    let start = (8 + 20 * slices.len()).div_ceil(align) * align;
    for s in slices {
        body.resize(body.len().div_ceil(align) * align, 0); // no padding after the last one
        let (cpu, _) = *macho_slices(s)?
            .first()
            .filter(|_| u32_le(s, 0) == Some(MH_MAGIC_64))
            .ok_or("a slice of a universal file must be a thin 64-bit Mach-O file")?;
        let off = start + body.len();
        header.extend(cpu.to_be_bytes());
        header.extend(u32_le(s, 8).unwrap_or(0).to_be_bytes()); // cpusubtype
        header.extend((off as u32).to_be_bytes());
        header.extend((s.len() as u32).to_be_bytes());
        header.extend(FAT_ALIGN_LOG2.to_be_bytes());
        body.extend_from_slice(s);
    }
    header.resize(start, 0);
    header.extend(body);
    Ok(header)
}

fn u16_le(b: &[u8], at: usize) -> Option<u16> {
    b.get(at..at + 2).map(|x| u16::from_le_bytes([x[0], x[1]]))
}

impl Platform {
    /// The folder name under `binaries/`.
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
            Platform::X86_64Linux => "x86_64-linux",
            Platform::X86_64Windows => "x86_64-windows",
            Platform::Aarch64Linux => "aarch64-linux",
            Platform::Darwin64 => "darwin64",
            Platform::X86_64Darwin => "x86_64-darwin",
            Platform::Aarch64Darwin => "aarch64-darwin",
        }
    }

    /// The file extension of the binary.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::X86_64Linux | Platform::Aarch64Linux => "so",
            Platform::Win64 | Platform::X86_64Windows => "dll",
            Platform::Darwin64 | Platform::X86_64Darwin | Platform::Aarch64Darwin => "dylib",
        }
    }

    /// The FMI version whose FMUs use this folder: "2.0" or "3.0".
    pub fn fmi_version(self) -> &'static str {
        match self {
            Platform::Linux64 | Platform::Win64 | Platform::Darwin64 => "2.0",
            _ => "3.0",
        }
    }

    /// What the binary `bytes` of this platform is, read from it: format, architecture and the
    /// oldest system that loads it (glibc floor, macOS deployment target).
    pub fn describe(self, bytes: &[u8]) -> String {
        match self {
            Platform::Linux64 | Platform::X86_64Linux | Platform::Aarch64Linux => {
                let arch = if self == Platform::Aarch64Linux {
                    "AArch64"
                } else {
                    "x86-64"
                };
                match elf_glibc_floor(bytes) {
                    Some((x, y)) => {
                        format!("{arch} ELF shared object; needs glibc {x}.{y} or newer")
                    }
                    None => format!("{arch} ELF shared object"),
                }
            }
            Platform::Win64 | Platform::X86_64Windows => {
                "x86-64 PE DLL; Windows 10 or newer".to_string()
            }
            Platform::Darwin64 | Platform::X86_64Darwin | Platform::Aarch64Darwin => {
                let slices = macho_slices(bytes).unwrap_or_default();
                let each: Vec<String> = slices
                    .iter()
                    .map(|(cpu, s)| {
                        let min = macho_minos(s).unwrap_or_else(|| "?".into());
                        format!("{} (macOS {min} or newer)", cpu_name(*cpu))
                    })
                    .collect();
                let kind = if slices.len() > 1 {
                    "universal Mach-O dylib"
                } else {
                    "Mach-O dylib"
                };
                format!("{kind}: {}; ad-hoc signed", each.join(" and "))
            }
        }
    }

    /// Is `bytes` a binary of this platform? A Linux platform needs a 64-bit little-endian ELF
    /// file whose `e_machine` is x86-64 (0x3E) or AArch64 (0xB7); a Windows platform a PE file
    /// (DOS "MZ" header, "PE\0\0" signature at `e_lfanew`) whose machine is x86-64 (0x8664).
    /// Catches a library passed for the wrong platform or built for the wrong architecture.
    fn check(self, bytes: &[u8]) -> Result<(), String> {
        let elf = |machine: u16, arch: &str| {
            if !bytes.starts_with(b"\x7fELF") {
                return Err("not an ELF file".to_string());
            }
            if bytes.get(4) != Some(&2) || bytes.get(5) != Some(&1) {
                return Err("not a 64-bit little-endian ELF file".to_string());
            }
            match u16_le(bytes, 18) {
                Some(m) if m == machine => Ok(()),
                Some(m) => Err(format!(
                    "ELF machine 0x{m:X}{}, not {arch} (0x{machine:X})",
                    match m {
                        EM_X86_64 => " (x86-64)",
                        EM_AARCH64 => " (AArch64)",
                        _ => "",
                    }
                )),
                None => Err("truncated ELF header".to_string()),
            }
        };
        let pe = || {
            if !bytes.starts_with(b"MZ") {
                return Err("not a PE file (no MZ header)".to_string());
            }
            let at = bytes
                .get(0x3C..0x40)
                .map(|x| u32::from_le_bytes([x[0], x[1], x[2], x[3]]) as usize);
            let Some(at) = at.filter(|&a| bytes.get(a..a + 4) == Some(b"PE\0\0")) else {
                return Err("not a PE file (no PE signature)".to_string());
            };
            match u16_le(bytes, at + 4) {
                Some(PE_AMD64) => Ok(()),
                Some(m) => Err(format!("PE machine 0x{m:X}, not x86-64 (0x8664)")),
                None => Err("truncated PE header".to_string()),
            }
        };
        let macho = |want: &[u32]| {
            let slices = macho_slices(bytes)?;
            let got: Vec<u32> = slices.iter().map(|s| s.0).collect();
            if got != want {
                let names = |c: &[u32]| c.iter().map(|&c| cpu_name(c)).collect::<Vec<_>>();
                return Err(format!(
                    "Mach-O architectures {:?}, not {:?}",
                    names(&got),
                    names(want)
                ));
            }
            Ok(())
        };
        match self {
            Platform::Linux64 | Platform::X86_64Linux => elf(EM_X86_64, "x86-64"),
            Platform::Aarch64Linux => elf(EM_AARCH64, "AArch64"),
            Platform::Win64 | Platform::X86_64Windows => pe(),
            Platform::X86_64Darwin => macho(&[CPU_X86_64]),
            Platform::Aarch64Darwin => macho(&[CPU_ARM64]),
            Platform::Darwin64 => macho(&[CPU_X86_64, CPU_ARM64]),
        }
    }
}

/// Where the bytes of a binary to package come from: a file (a build's output), or memory (a
/// file the packager makes, such as the universal macOS file of [`universal_macho`], which so
/// needs no scratch copy on disk; `name` names it in messages).
#[derive(Clone, Copy, Debug)]
pub enum Source<'a> {
    File(&'a Path),
    Bytes { name: &'a str, bytes: &'a [u8] },
}

impl<'a> From<&'a Path> for Source<'a> {
    fn from(p: &'a Path) -> Self {
        Source::File(p)
    }
}

impl<'a> From<&'a PathBuf> for Source<'a> {
    fn from(p: &'a PathBuf) -> Self {
        Source::File(p)
    }
}

impl Source<'_> {
    fn name(&self) -> String {
        match self {
            Source::File(p) => p.display().to_string(),
            Source::Bytes { name, .. } => name.to_string(),
        }
    }
    fn read(&self) -> Result<Vec<u8>, String> {
        match self {
            Source::File(p) => std::fs::read(p).map_err(|e| format!("{}: {e}", p.display())),
            Source::Bytes { bytes, .. } => Ok(bytes.to_vec()),
        }
    }
}

/// How the binaries of a platform were tested, in the packager's words: the "tested" column of
/// the FMU's documentation page (a project's test campaign is not the layer's to know).
pub type Tested = fn(Platform) -> &'static str;

/// Package `M` with a linux64 binary only. `library` is the cdylib built for it; the FMU goes to
/// `out_dir/<id>.fmu`. Refuses a library whose compiled-in GUID differs from the description
/// derived now.
pub fn write_fmu<M: Model>(
    tested: Tested,
    library: &Path,
    out_dir: &Path,
) -> Result<PathBuf, String> {
    write_fmu_for::<M, &Path>(tested, &[(Platform::Linux64, library)], out_dir)
}

/// Package the FMI 2.0 edition of `M` with one binary per FMI 2.0 platform in `binaries`
/// (`linux64`, `win64`, `darwin64`; at least one, each platform at most once; the FMU lists
/// them in the order of [`Platform`] whatever the order given). Every binary must be a binary
/// of its platform (format and architecture) and contain the GUID of the description derived
/// now, so all of them were built from the same declarations as the packed
/// `modelDescription.xml`. `tested` gives the documentation page's words on each platform.
pub fn write_fmu_for<'a, M: Model, S: Into<Source<'a>> + Copy>(
    tested: Tested,
    binaries: &[(Platform, S)],
    out_dir: &Path,
) -> Result<PathBuf, String> {
    let (xml, guid) = crate::describe::fmi2::describe::<M>().map_err(|e| e.to_string())?;
    let md = model_description::read(&xml).map_err(|e| e.to_string())?;
    let bins = read_checked(&guid, &sorted::<M, S>(binaries, "2.0")?)?;
    let html = model_description::to_html(&md, &rows(&bins, tested));
    zip_fmu::<M>(&xml, bins, &html, out_dir)
}

/// Package the FMI 3.0 edition of `M`: its 3.0 `modelDescription.xml` (the same variables and
/// value references as the 2.0 one, plus `time`; instantiationToken = the 2.0 GUID), one binary
/// per FMI 3.0 platform in `binaries` (`x86_64-linux`, `x86_64-windows`, `aarch64-linux`,
/// `x86_64-darwin`, `aarch64-darwin`) and the 3.0 documentation page. The same checks as
/// [`write_fmu_for`]: every binary must be a binary of its platform (architecture included)
/// and contain the instantiation token. The FMU goes to `out_dir/<id>.fmu`; pass a directory
/// of its own (the 2.0 FMU has the same name), e.g. `target/fmu/fmi3`.
pub fn write_fmu3_for<'a, M: Model, S: Into<Source<'a>> + Copy>(
    tested: Tested,
    binaries: &[(Platform, S)],
    out_dir: &Path,
) -> Result<PathBuf, String> {
    let (xml, token) = crate::describe::fmi3::describe3::<M>().map_err(|e| e.to_string())?;
    let md =
        model_description::fmi3::read(&xml).map_err(|e| format!("FMI 3.0 description: {e}"))?;
    let bins = read_checked(&token, &sorted::<M, S>(binaries, "3.0")?)?;
    let html = model_description::to_html3(&md, &rows(&bins, tested));
    zip_fmu::<M>(&xml, bins, &html, out_dir)
}

/// The binaries in the order of [`Platform`], after checking that there is at least one, each
/// platform at most once, and only platforms of FMI `version`.
fn sorted<'a, M: Model, S: Into<Source<'a>> + Copy>(
    binaries: &[(Platform, S)],
    version: &str,
) -> Result<Vec<(Platform, Source<'a>)>, String> {
    let id = M::info().model_identifier;
    if binaries.is_empty() {
        return Err(format!("{id}: no binary to package"));
    }
    if let Some((p, _)) = binaries.iter().find(|b| b.0.fmi_version() != version) {
        return Err(format!(
            "{id}: binaries/{} is an FMI {} platform folder, not one of an FMI {version} FMU",
            p.folder(),
            p.fmi_version()
        ));
    }
    let mut bins: Vec<(Platform, Source)> = binaries.iter().map(|&(p, s)| (p, s.into())).collect();
    bins.sort_by_key(|b| b.0);
    if let Some(w) = bins.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(format!("{id}: two binaries for {}", w[0].0.folder()));
    }
    Ok(bins)
}

/// The bytes of each binary, after checking that it carries `token` (the GUID; the
/// instantiationToken of 3.0 is the 2.0 GUID) and is a binary of its platform.
fn read_checked(
    token: &str,
    bins: &[(Platform, Source)],
) -> Result<Vec<(Platform, Vec<u8>)>, String> {
    bins.iter()
        .map(|&(platform, source)| {
            let bytes = source.read()?;
            if !bytes.windows(token.len()).any(|w| w == token.as_bytes()) {
                return Err(format!(
                    "{} does not contain GUID {token}: it was built from other declarations; rebuild it",
                    source.name()
                ));
            }
            if let Err(why) = platform.check(&bytes) {
                return Err(format!(
                    "{} is not a {} binary: {why}",
                    source.name(),
                    platform.folder()
                ));
            }
            Ok((platform, bytes))
        })
        .collect()
}

/// The rows of the documentation page's platform table, read from the packed binaries.
fn rows(bins: &[(Platform, Vec<u8>)], tested: Tested) -> Vec<model_description::PlatformRow> {
    bins.iter()
        .map(|(p, bytes)| model_description::PlatformRow {
            folder: p.folder().to_string(),
            binary: p.describe(bytes),
            tested: tested(*p).to_string(),
        })
        .collect()
}

/// Write the ZIP: modelDescription.xml, the binaries, documentation/index.html, in that order,
/// with a fixed time stamp and permissions.
fn zip_fmu<M: Model>(
    xml: &str,
    bins: Vec<(Platform, Vec<u8>)>,
    html: &str,
    out_dir: &Path,
) -> Result<PathBuf, String> {
    let id = M::info().model_identifier;
    let mut entries: Vec<(String, Vec<u8>)> =
        vec![("modelDescription.xml".into(), xml.as_bytes().to_vec())];
    for (platform, bytes) in bins {
        let name = format!(
            "binaries/{}/{id}.{}",
            platform.folder(),
            platform.extension()
        );
        entries.push((name, bytes));
    }
    entries.push(("documentation/index.html".into(), html.as_bytes().to_vec()));

    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .last_modified_time(zip::DateTime::default())
        .unix_permissions(0o644);
    for (name, bytes) in &entries {
        zip.start_file(name.as_str(), opts)
            .map_err(|e| format!("{name}: {e}"))?;
        zip.write_all(bytes).map_err(|e| format!("{name}: {e}"))?;
    }
    zip.finish()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}
