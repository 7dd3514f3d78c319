//! Field maps from a real recording: the strips and animations `analyze` writes.

use crate::procs::bin;
use crate::util::repo;

/// Width and height of a PNG, from its IHDR chunk.
fn png_size(b: &[u8]) -> (u32, u32) {
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let be = |k: usize| u32::from_be_bytes([b[k], b[k + 1], b[k + 2], b[k + 3]]);
    (be(16), be(20))
}

/// Frames of a GIF: walks its blocks (extensions, images, trailer).
fn gif_frames(b: &[u8]) -> usize {
    assert!(
        b.starts_with(b"GIF89a") || b.starts_with(b"GIF87a"),
        "not a GIF"
    );
    let table = |flags: u8| {
        if flags & 0x80 != 0 {
            3 << ((flags & 7) + 1)
        } else {
            0
        }
    };
    let mut k = 13 + table(b[10]);
    let skip_sub_blocks = |mut k: usize| {
        while b[k] != 0 {
            k += 1 + b[k] as usize;
        }
        k + 1
    };
    let mut frames = 0;
    loop {
        match b[k] {
            0x21 => k = skip_sub_blocks(k + 2),
            0x2c => {
                frames += 1;
                k = skip_sub_blocks(k + 10 + table(b[k + 9]) + 1);
            }
            0x3b => return frames,
            x => panic!("bad GIF block {x:#x} at {k}"),
        }
    }
}

#[test]
fn the_demo_recording_gives_strips_and_animations_of_both_fields() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = bin()
        .args(["analyze", "--input"])
        .arg(repo("recordings/demo.mcap"))
        .arg("--out")
        .arg(dir.path())
        .output()
        .expect("analyze");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let maps = dir.path().join("demo/md/maps");
    // One frame per snapshot of the run: as many as timeseries.csv has rows.
    let rows = std::fs::read_to_string(dir.path().join("demo/md/timeseries.csv"))
        .expect("timeseries")
        .lines()
        .count()
        - 1;
    for f in ["density", "vorticity"] {
        let png = std::fs::read(maps.join(format!("run-0-{f}.png"))).expect("strip");
        let (w, h) = png_size(&png);
        // Seven panels of 200 px (the most a strip shows) plus margins and colour bar.
        assert_eq!((w, h), (7 * 208 + 110, 256 + 24), "{f}");
        let gif = std::fs::read(maps.join(format!("run-0-{f}.gif"))).expect("animation");
        assert_eq!(gif_frames(&gif), rows, "{f}");
    }
}
