//! Hostile-input tests of the `.pt` reader: handcrafted attacks, proptest mutations (quick, in
//! every test run), and a long mutation loop behind `#[ignore]`:
//!
//! `FUZZ_SECS=600 cargo test --release -p physhsi-motion --test fuzz -- --ignored --nocapture`
//!
//! Mutations target three layers separately, because the zip layer's CRC check would reject most
//! byte flips before the pickle machine sees them: the raw file (zip parsing), the pickle stream
//! (run directly with the file's real storages), and `.npy` decoding.

use std::collections::HashMap;
use std::io::Read;
use std::path::Path;

use physhsi_motion::npy::{decode_npy, encode_npy};
use physhsi_motion::pt::pickle::{Limits, unpickle};
use physhsi_motion::pt::{DType, Tensor, read_pt_bytes};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

struct Sample {
    file: Vec<u8>,
    pickle: Vec<u8>,
    storages: HashMap<String, Vec<u8>>,
}

fn load_sample(path: &Path) -> Sample {
    let file = std::fs::read(path).expect("sample reads");
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(file.clone())).expect("zip");
    let mut pickle = Vec::new();
    let mut storages = HashMap::new();
    for i in 0..zip.len() {
        let mut e = zip.by_index(i).expect("entry");
        let name = e.name().expect("name").into_owned();
        let mut bytes = Vec::new();
        e.read_to_end(&mut bytes).expect("entry reads");
        if name.ends_with("data.pkl") {
            pickle = bytes;
        } else if let Some((_, key)) = name.rsplit_once("/data/") {
            storages.insert(key.to_owned(), bytes);
        }
    }
    Sample { file, pickle, storages }
}

fn run_pickle(s: &Sample, pickle: &[u8]) {
    let limits = Limits { max_total_bytes: 64 << 20, ..Limits::default() };
    let mut load = |key: &str, dtype: DType, numel: usize| -> Result<Tensor, String> {
        let b = s.storages.get(key).ok_or("no such storage")?;
        let need = numel.checked_mul(dtype.size()).ok_or("overflow")?;
        if b.len() < need {
            return Err("short storage".into());
        }
        Tensor::from_bytes(dtype, vec![numel], b[..need].to_vec()).map_err(|e| e.to_string())
    };
    let _ = unpickle(pickle, &limits, &mut load);
}

fn mutate(rng: &mut ChaCha8Rng, data: &[u8]) -> Vec<u8> {
    let mut d = data.to_vec();
    for _ in 0..rng.random_range(1..8) {
        if d.is_empty() {
            d.push(rng.random());
            continue;
        }
        let at = rng.random_range(0..d.len());
        match rng.random_range(0..6) {
            0 => d[at] ^= 1 << rng.random_range(0..8),
            1 => d[at] = rng.random(),
            2 => d.truncate(at),
            3 => d.insert(at, rng.random()),
            4 => {
                d.remove(at);
            }
            _ => {
                // Interesting values: opcode bytes and large lengths.
                let v: [u8; 4] = [0xff, 0xff, 0xff, 0x7f];
                for (k, b) in v.iter().enumerate() {
                    if at + k < d.len() {
                        d[at + k] = *b;
                    }
                }
            }
        }
    }
    d
}

fn samples() -> Option<Vec<Sample>> {
    let assets = physhsi_assets::for_test("fuzz")?;
    let ds = assets.dataset_dir();
    Some(
        [
            "dataset_carrybox/pickUp/pickup1.pt",
            "stable_sit_pos/000_box.pt",
            "dataset_liedown/lieDown/SAMP+__+Subject+__+lie_down_8_stageII.pt",
        ]
        .iter()
        .map(|f| load_sample(&ds.join(f)))
        .collect(),
    )
}

#[test]
fn handcrafted_attacks_fail_cleanly() {
    let limits = Limits::default();
    let mut no_storage = |_: &str, _: DType, _: usize| -> Result<Tensor, String> { Err("none".into()) };
    // Deep nesting: 100 000 nested lists.
    let mut deep = vec![0x80, 2];
    deep.extend(std::iter::repeat_n(b']', 100_000));
    deep.extend(std::iter::repeat_n(b'a', 99_999));
    deep.push(b'.');
    let e = unpickle(&deep, &limits, &mut no_storage).unwrap_err();
    assert!(e.reason.contains("nesting"), "{e}");
    // Memo amplification: a list doubled by DUP + APPENDS 60 times.
    let mut amp = vec![0x80, 2, b']'];
    for _ in 0..60 {
        amp.extend([b'q', 0, b'(', b'h', 0, b'h', 0, b'l', b'a']);
    }
    amp.push(b'.');
    let small = Limits { max_total_bytes: 1 << 20, ..Limits::default() };
    let e = unpickle(&amp, &small, &mut no_storage).unwrap_err();
    assert!(e.reason.contains("memory budget") || e.reason.contains("nesting"), "{e}");
    // A string claiming 2 GiB.
    let e = unpickle(&[0x80, 2, b'X', 0xff, 0xff, 0xff, 0x7f, b'a'], &limits, &mut no_storage).unwrap_err();
    assert!(e.reason.contains("truncated"), "{e}");
    // Unknown opcode, empty stream, stack underflow.
    assert!(unpickle(&[0xfe], &limits, &mut no_storage).unwrap_err().reason.contains("opcode 0xfe"));
    assert!(unpickle(&[], &limits, &mut no_storage).unwrap_err().reason.contains("truncated"));
    assert!(unpickle(b"a.", &limits, &mut no_storage).unwrap_err().reason.contains("underflow"));
    // Not a zip, legacy pickle.
    let e = read_pt_bytes(Path::new("x.pt"), b"hello", &limits).unwrap_err().to_string();
    assert!(e.starts_with("x.pt: not a torch zip archive"), "{e}");
    let e = read_pt_bytes(Path::new("old.pt"), &[0x80, 2, b'.'], &limits).unwrap_err().to_string();
    assert!(e.contains("legacy"), "{e}");
}

#[test]
fn a_view_past_its_storage_is_rejected() {
    // ('storage', FloatStorage, '0', 'cpu', 4) viewed with offset 2, size (4,), stride (1,).
    let mut p: Vec<u8> = vec![0x80, 2];
    p.extend(b"ctorch._utils\n_rebuild_tensor_v2\n(");
    p.extend(b"(X\x07\x00\x00\x00storagectorch\nFloatStorage\nX\x01\x00\x00\x000X\x03\x00\x00\x00cpuK\x04tQ");
    p.extend(b"K\x02K\x04\x85K\x01\x85\x89)tR.");
    let mut load = |_: &str, d: DType, n: usize| {
        Tensor::from_bytes(d, vec![n], vec![0; 4 * n]).map_err(|e| e.to_string())
    };
    let e = unpickle(&p, &Limits::default(), &mut load).unwrap_err();
    assert!(e.reason.contains("exceeds its storage of 4 elements"), "{e}");
    // The same view with offset 0 is fine.
    let mut ok = p.clone();
    let pos = ok.windows(2).position(|w| w == b"K\x02").expect("offset opcode");
    ok[pos + 1] = 0;
    assert!(unpickle(&ok, &Limits::default(), &mut load).is_ok());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn mutated_inputs_never_panic(seed in any::<u64>()) {
        let Some(samples) = samples() else { return Ok(()) };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let s = &samples[(seed % samples.len() as u64) as usize];
        let _ = read_pt_bytes(Path::new("m.pt"), &mutate(&mut rng, &s.file), &Limits::default());
        run_pickle(s, &mutate(&mut rng, &s.pickle));
        let t = Tensor::from_f32(vec![2, 2], &[1.0, 2.0, 3.0, 4.0]).expect("fits");
        let _ = decode_npy(&mutate(&mut rng, &encode_npy(&t)));
    }
}

#[test]
#[ignore = "long fuzz loop; run in release with FUZZ_SECS (default 600)"]
fn fuzz_long() {
    let Some(samples) = samples() else { return };
    let secs: u64 = std::env::var("FUZZ_SECS").ok().and_then(|s| s.parse().ok()).unwrap_or(600);
    let start = std::time::Instant::now();
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut n, mut panics) = (0u64, 0u64);
    while start.elapsed().as_secs() < secs {
        let s = &samples[rng.random_range(0..samples.len())];
        let file = mutate(&mut rng, &s.file);
        let pickle = mutate(&mut rng, &s.pickle);
        let r = std::panic::catch_unwind(|| {
            let _ = read_pt_bytes(Path::new("m.pt"), &file, &Limits::default());
            run_pickle(s, &pickle);
        });
        if r.is_err() {
            panics += 1;
            let dir = std::env::temp_dir().join("physhsi_fuzz");
            let _ = std::fs::create_dir_all(&dir);
            let _ = std::fs::write(dir.join(format!("panic_{n}.pt")), &file);
            let _ = std::fs::write(dir.join(format!("panic_{n}.pkl")), &pickle);
        }
        n += 1;
    }
    println!("fuzz: {n} inputs in {:.0} s, {panics} panics", start.elapsed().as_secs_f64());
    assert_eq!(
        panics,
        0,
        "panicking inputs saved under {}",
        std::env::temp_dir().join("physhsi_fuzz").display()
    );
}
