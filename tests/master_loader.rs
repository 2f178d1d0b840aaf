//! The master's FMU loader and unpacker on hand-made archives (no packed unit needed): the typed
//! function table against a C unit that writes non-canonical `bool` bytes, the size caps checked on
//! the bytes actually decompressed, and nothing left behind by an unpack that fails or panics.

use railbridge::master::archive::{unpack_with, UnpackLimits, DIR_PREFIX};
use railbridge::master::loader::{Fmu, LogSink, Status, FMI3_FUNCTIONS};
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("railbridge-loader-test-{tag}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// The unpack directories under `base`.
fn unpack_dirs(base: &Path) -> Vec<String> {
    fs::read_dir(base).unwrap().flatten().filter_map(|e| e.file_name().into_string().ok()).filter(|n| n.starts_with(DIR_PREFIX)).collect()
}

fn write_zip(path: &Path, entries: &[(&str, &[u8])], method: zip::CompressionMethod) {
    let mut w = zip::ZipWriter::new(fs::File::create(path).unwrap());
    for (name, data) in entries {
        w.start_file(*name, zip::write::SimpleFileOptions::default().compression_method(method)).unwrap();
        w.write_all(data).unwrap();
    }
    w.finish().unwrap();
}

/// Overwrite the unpacked size that entry `name` declares, in its local header and in the central
/// directory, with `size` (an archive that lies about its size; the data and CRC stay genuine).
fn patch_declared_size(path: &Path, name: &str, size: u32) {
    let mut z = fs::read(path).unwrap();
    let u16_at = |z: &[u8], i: usize| u16::from_le_bytes([z[i], z[i + 1]]) as usize;
    let u32_at = |z: &[u8], i: usize| u32::from_le_bytes(z[i..i + 4].try_into().unwrap()) as usize;
    let eocd = z.len() - 22;
    assert_eq!(u32_at(&z, eocd), 0x0605_4b50, "no archive comment expected");
    let (count, mut at) = (u16_at(&z, eocd + 10), u32_at(&z, eocd + 16));
    let mut found = false;
    for _ in 0..count {
        assert_eq!(u32_at(&z, at), 0x0201_4b50);
        let (n, x, c) = (u16_at(&z, at + 28), u16_at(&z, at + 30), u16_at(&z, at + 32));
        if &z[at + 46..at + 46 + n] == name.as_bytes() {
            let local = u32_at(&z, at + 42);
            assert_eq!(u32_at(&z, local), 0x0403_4b50);
            z[at + 24..at + 28].copy_from_slice(&size.to_le_bytes());
            z[local + 22..local + 26].copy_from_slice(&size.to_le_bytes());
            found = true;
        }
        at += 46 + n + x + c;
    }
    assert!(found, "{name} not in {}", path.display());
    fs::write(path, z).unwrap();
}

#[test]
fn an_entry_that_decompresses_beyond_its_declared_size_is_stopped_at_the_limit_and_leaves_nothing() {
    let base = tmpdir("lie");
    let p = base.join("lie.fmu");
    let limits = UnpackLimits { per_entry: 1 << 20, total: 3 << 19 };
    // 2 MiB of zeros declared as 2 KiB: only the decompressed byte count can catch it.
    write_zip(&p, &[("modelDescription.xml", b"<x/>"), ("resources/bomb", &vec![0u8; 2 << 20])], zip::CompressionMethod::Deflated);
    patch_declared_size(&p, "resources/bomb", 2048);
    let e = unpack_with(&p, &base, limits).err().expect("refused").to_string();
    assert_eq!(
        e,
        format!("{}: refused entry \"resources/bomb\": it unpacks to more than 1 MiB (it declares 2048 bytes), over the limit of 1 MiB (1048576 bytes) per entry", p.display())
    );
    // The first entry was written before the second failed: the directory is gone with the error.
    assert!(unpack_dirs(&base).is_empty(), "{:?}", unpack_dirs(&base));

    // Two entries under the per-entry cap whose sum passes the total cap (1.5 MiB), the second lying.
    let q = base.join("lie2.fmu");
    write_zip(&q, &[("modelDescription.xml", b"<x/>"), ("a", &vec![0u8; 900 << 10]), ("b", &vec![0u8; 900 << 10])], zip::CompressionMethod::Deflated);
    patch_declared_size(&q, "b", 100);
    let e = unpack_with(&q, &base, limits).err().expect("refused").to_string();
    assert!(e.contains("refused entry \"b\": the entries up to it unpack to more than 1.5 MiB (it declares 100 bytes), over the limit of 1.5 MiB (1572864 bytes) for all entries together"), "{e}");
    assert!(unpack_dirs(&base).is_empty());
    fs::remove_dir_all(base).unwrap();
}

#[test]
fn a_damaged_entry_midway_leaves_nothing() {
    let base = tmpdir("damaged");
    let p = base.join("damaged.fmu");
    let payload = b"0123456789abcdef0123456789abcdef";
    write_zip(&p, &[("modelDescription.xml", b"<x/>"), ("resources/a", payload), ("resources/b", payload)], zip::CompressionMethod::Stored);
    // Flip a byte of the last stored copy of the payload: its CRC no longer matches.
    let mut z = fs::read(&p).unwrap();
    let at = z.windows(payload.len()).rposition(|w| w == payload).unwrap();
    z[at] ^= 0xff;
    fs::write(&p, z).unwrap();
    let e = unpack_with(&p, &base, UnpackLimits::default()).err().expect("refused").to_string();
    assert!(e.contains("not a valid FMU (zip) archive") && e.contains("resources/b"), "{e}");
    assert!(unpack_dirs(&base).is_empty(), "{:?}", unpack_dirs(&base));
    fs::remove_dir_all(base).unwrap();
}

#[test]
fn a_panic_while_an_fmu_is_unpacked_removes_its_directory() {
    let base = tmpdir("panic");
    let p = base.join("ok.fmu");
    write_zip(&p, &[("modelDescription.xml", b"<x/>"), ("resources/a", b"a")], zip::CompressionMethod::Deflated);
    let (b, q) = (base.clone(), p.clone());
    let (tx, rx) = std::sync::mpsc::channel();
    let joined = std::thread::spawn(move || {
        let u = unpack_with(&q, &b, UnpackLimits::default()).unwrap();
        tx.send(u.dir().to_path_buf()).unwrap();
        panic!("a failure while the unit is in use");
    })
    .join();
    assert!(joined.is_err());
    let dir = rx.recv().unwrap();
    assert!(dir.starts_with(&base) && !dir.exists(), "{} left behind", dir.display());
    fs::remove_dir_all(base).unwrap();
}

/// C source of a unit that exports all 75 functions; the ones the test calls write `bool` bytes that
/// are true but not 1, as C code may (a cast, a memcpy, a bit field).
fn fake_unit_source() -> String {
    let implemented = ["fmi3GetVersion", "fmi3InstantiateCoSimulation", "fmi3FreeInstance", "fmi3GetBoolean", "fmi3SetBoolean", "fmi3DoStep"];
    let mut c = String::from(
        r#"#include <stddef.h>
#include <string.h>
static int instance;
static unsigned char stored[4];
const char* fmi3GetVersion(void) { return "3.0"; }
void* fmi3InstantiateCoSimulation(const char* name, const char* token, const char* res, _Bool visible, _Bool logging,
    _Bool event_mode, _Bool early, const unsigned* req, size_t n_req, void* env, void* log, void* update) {
    return strcmp(token, "{fake-token}") == 0 ? &instance : NULL;
}
void fmi3FreeInstance(void* i) {}
/* vr 0..9: vr * 127 (0, 127, 254); vr 10..13: what fmi3SetBoolean stored. */
int fmi3GetBoolean(void* i, const unsigned* vr, size_t n, unsigned char* v, size_t nv) {
    for (size_t k = 0; k < n && k < nv; k++) v[k] = vr[k] < 10 ? (unsigned char)(vr[k] * 127) : stored[vr[k] - 10];
    return 0;
}
/* Accepts only canonical C bools (0 or 1), as a strict unit would. */
int fmi3SetBoolean(void* i, const unsigned* vr, size_t n, const unsigned char* v, size_t nv) {
    for (size_t k = 0; k < n && k < nv; k++) { if (v[k] > 1 || vr[k] < 10 || vr[k] > 13) return 3; stored[vr[k] - 10] = v[k]; }
    return 0;
}
/* Asks to terminate, with the byte 2, once t >= 1. */
int fmi3DoStep(void* i, double t, double h, _Bool no_set, unsigned char* event, unsigned char* terminate,
    unsigned char* early, double* last) {
    *event = 0; *terminate = t >= 1.0 ? 2 : 0; *early = 0; *last = t + h;
    return 0;
}
"#,
    );
    for name in FMI3_FUNCTIONS.iter().filter(|n| !implemented.contains(n)) {
        c.push_str(&format!("int {name}(void) {{ return 3; }}\n"));
    }
    c
}

const FAKE_DESCRIPTION: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="fake" instantiationToken="{fake-token}">
  <CoSimulation modelIdentifier="fake"/>
  <ModelVariables>
    <Boolean name="b0" valueReference="0" causality="output" variability="discrete"/>
    <Boolean name="b1" valueReference="1" causality="output" variability="discrete"/>
    <Boolean name="b2" valueReference="2" causality="output" variability="discrete"/>
    <Boolean name="in0" valueReference="10" causality="input" variability="discrete" start="false"/>
    <Boolean name="in1" valueReference="11" causality="input" variability="discrete" start="false"/>
  </ModelVariables>
</fmiModelDescription>
"#;

#[test]
fn booleans_written_by_the_unit_are_read_as_bytes_non_zero_true() {
    let d = tmpdir("bool");
    let c = d.join("fake.c");
    fs::write(&c, fake_unit_source()).unwrap();
    let so = d.join("fake.so");
    let st = std::process::Command::new("gcc").args(["-shared", "-fPIC", "-o"]).arg(&so).arg(&c).status().expect("gcc is needed for this test");
    assert!(st.success());
    let fmu = d.join("fake.fmu");
    let bin = fs::read(&so).unwrap();
    write_zip(&fmu, &[("modelDescription.xml", FAKE_DESCRIPTION.as_bytes()), ("binaries/x86_64-linux/fake.so", &bin)], zip::CompressionMethod::Deflated);

    let fmu = Fmu::load(&fmu).unwrap();
    assert_eq!(fmu.library().version(), "3.0");
    let sink: LogSink = Arc::new(|_: &str, _, _: &str, _: &str| {});
    let mut inst = fmu.instantiate("fake", false, sink).unwrap();
    let mut out = [true, false, false];
    inst.get_bool(&[0, 1, 2], &mut out).unwrap();
    assert_eq!(out, [false, true, true], "bytes 0, 127, 254");
    // What the master sends is canonical (0 or 1), and comes back as it went.
    inst.set_bool(&[10, 11], &[true, false]).unwrap();
    inst.get_bool(&[10, 11], &mut out[..2]).unwrap();
    assert_eq!(out[..2], [true, false]);
    // terminateSimulation: 0 before t = 1, the byte 2 from then on.
    assert_eq!(inst.do_step(0.5, 0.5).unwrap(), (Status::Ok, false));
    let (status, terminate) = inst.do_step(1.0, 0.5).unwrap();
    assert_eq!((status, u8::from(terminate)), (Status::Ok, 1));
    drop(inst);
    let dir = fmu.unpacked_dir().to_path_buf();
    drop(fmu);
    assert!(!dir.exists());
    fs::remove_dir_all(d).unwrap();
}
