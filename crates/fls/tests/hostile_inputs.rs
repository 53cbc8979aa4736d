//! Hostile inputs through the binary (issue 31): a FIFO, /dev/zero, a huge sparse file, absurd
//! numbers, too many points, a picture that declares 20,000 px a side, a frame that breaks in the
//! middle of `fls localize -o`. Each must exit 2 with a message naming the input, quickly, and
//! leave no output behind. (These inputs hung, aborted or exited 0 before the input limits.)
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a failed unwrap is a failed test

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use assert_cmd::Command;

fn fls() -> Command {
    Command::cargo_bin("fls").unwrap()
}

/// A PNG whose header declares `side` × `side` pixels and which holds no image data.
fn png_declaring(path: &Path, side: u32) {
    fn crc32(bytes: &[u8]) -> u32 {
        // CRC-32 (IEEE), bit by bit: enough for one 17-byte chunk in a test.
        let mut c = 0xFFFF_FFFFu32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&side.to_be_bytes());
    ihdr.extend_from_slice(&side.to_be_bytes());
    ihdr.extend_from_slice(&[8, 0, 0, 0, 0]); // 8-bit grey, deflate, no filter, no interlace
    let mut bytes = b"\x89PNG\r\n\x1a\n".to_vec();
    bytes.extend_from_slice(&13u32.to_be_bytes());
    bytes.extend_from_slice(&ihdr);
    bytes.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    std::fs::write(path, bytes).unwrap();
}

/// One hostile case: the arguments, a text the message must contain, and a file that must not exist
/// afterwards.
struct Case {
    name: &'static str,
    args: Vec<String>,
    says: &'static str,
    leaves_no: Option<PathBuf>,
}

#[test]
fn hostile_inputs_exit_2_quickly_naming_the_input_and_leave_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let p = |name: &str| d.join(name).display().to_string();
    let fifo = d.join("strokes.fifo");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let sparse = d.join("huge.csv");
    std::fs::File::create(&sparse).unwrap().set_len(2 << 30).unwrap();
    std::fs::write(d.join("far.json"), "[[[0, 0, 0], [1e308, 2, 0]]]").unwrap();
    let many: Vec<String> =
        (0..25_000).map(|i| format!("[{}, {}, 0]", i as f64 * 1e-3, (i % 2) as f64)).collect();
    std::fs::write(d.join("many.json"), format!("[[{}]]", many.join(","))).unwrap();
    let header =
        "t_s,x_m,y_m,z_m,est_x_m,est_y_m,est_z_m,sp_x_m,sp_y_m,sp_z_m,led,battery_v,mode,phase,pass\n";
    std::fs::write(d.join("far.csv"), format!("{header}0,1e308,0,1,0,0,1,0,0,1,1,8.4,GUIDED,trajectory,1\n"))
        .unwrap();
    fls().args(["plan", "N", "-o"]).arg(d.join("N.json")).assert().success();
    png_declaring(&d.join("bomb.png"), 20_000);
    let frames = d.join("frames");
    std::fs::create_dir(&frames).unwrap();
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fls-vision/tests/fixtures");
    std::fs::copy(fixture.join("frame_0000.pgm"), frames.join("a_good.pgm")).unwrap();
    std::fs::write(frames.join("b_truncated.pgm"), b"P5\n640 480\n255\n0123456789").unwrap();
    let config = fixture.join("innomaker_gs_camera_config.json").display().to_string();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let cases = vec![
        Case {
            name: "FIFO",
            args: s(&["plan", "X", "--strokes", &fifo.display().to_string()]),
            says: "not a regular file",
            leaves_no: None,
        },
        Case {
            name: "/dev/zero",
            args: s(&["plan", "X", "--strokes", "/dev/zero"]),
            says: "not a regular file",
            leaves_no: None,
        },
        Case {
            name: "1e308",
            args: s(&["plan", "X", "--strokes", &p("far.json"), "-o", &p("far.out.json")]),
            says: "beyond",
            leaves_no: Some(d.join("far.out.json")),
        },
        Case {
            name: "25,000 points",
            args: s(&["plan", "X", "--strokes", &p("many.json")]),
            says: "control points",
            leaves_no: None,
        },
        Case {
            name: "2 GiB sparse log",
            args: s(&["metric", "--flight", &p("huge.csv"), "--trajectory", &p("N.json")]),
            says: "MiB",
            leaves_no: None,
        },
        Case {
            name: "1e308 log",
            args: s(&["metric", "--flight", &p("far.csv"), "--trajectory", &p("N.json")]),
            says: "beyond",
            leaves_no: None,
        },
        Case {
            name: "/dev/zero config",
            args: s(&["localize", "--config", "/dev/zero", &frames.display().to_string()]),
            says: "not a regular file",
            leaves_no: None,
        },
        Case {
            name: "PNG bomb",
            args: s(&["legibility", &p("bomb.png")]),
            says: "bomb.png",
            leaves_no: None,
        },
        Case {
            name: "a frame that breaks half-way",
            args: s(&["localize", "--config", &config, &frames.display().to_string(), "-o", &p("loc.jsonl")]),
            says: "b_truncated.pgm",
            leaves_no: Some(d.join("loc.jsonl")),
        },
    ];
    for case in cases {
        let started = Instant::now();
        let out = fls().args(&case.args).timeout(Duration::from_secs(20)).assert().code(2);
        let stderr = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        assert!(started.elapsed() < Duration::from_secs(10), "{}: took {:?}", case.name, started.elapsed());
        assert!(stderr.contains(case.says) && !stderr.contains("panicked"), "{}: {stderr}", case.name);
        if let Some(path) = &case.leaves_no {
            assert!(!path.exists(), "{}: left {}", case.name, path.display());
            let tmp = path.with_extension(format!("{}.tmp", path.extension().unwrap().to_str().unwrap()));
            assert!(!tmp.exists(), "{}: left {}", case.name, tmp.display());
        }
    }
}
