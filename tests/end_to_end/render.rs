//! `c2hrl render` through the binary: a trained cell's policy drawn offscreen by MuJoCo's
//! renderer (EGL, software rasteriser) into a GIF that decodes to frames of the requested
//! size, which move.

use std::path::Path;

use crate::common::{c2hrl, text};

/// The frames of a GIF file, as RGBA buffers, and its size.
fn decode(path: &Path) -> ((u16, u16), Vec<Vec<u8>>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(path).unwrap()).unwrap();
    let size = (decoder.width(), decoder.height());
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height), size, "every frame covers the whole image");
        frames.push(frame.buffer.to_vec());
    }
    (size, frames)
}

#[test]
fn a_policy_renders_to_a_gif_of_moving_frames() {
    let dir = tempfile::tempdir().unwrap();
    let cell = dir.path().join("halfcheetah-td3");
    let args = "train --task halfcheetah --method td3 --total-steps 200 --eval-freq-steps 100 --eval-episodes 1 --out";
    let mut args: Vec<&str> = args.split(' ').collect();
    args.push(cell.to_str().unwrap());
    let trained = c2hrl(&args);
    assert!(trained.status.success(), "{}", text(&trained));
    // HalfCheetah never terminates, so 30 frames at 25 frames/s (one per 0.05 s step, as
    // near as the step allows) are exactly 1.5 s.
    let gif = dir.path().join("cheetah.gif");
    let policy = cell.join("policy.safetensors");
    let rendered = c2hrl(&[
        "render",
        policy.to_str().unwrap(),
        "--out",
        gif.to_str().unwrap(),
        "--seconds",
        "1.5",
        "--size",
        "160x120",
    ]);
    assert!(rendered.status.success(), "{}", text(&rendered));
    assert!(text(&rendered).contains("30 frames of halfcheetah"), "{}", text(&rendered));
    let (size, frames) = decode(&gif);
    assert_eq!(size, (160, 120));
    assert_eq!(frames.len(), 30);
    let moving = frames.windows(2).filter(|pair| pair[0] != pair[1]).count();
    assert!(moving >= 25, "only {moving} of 29 consecutive frames differ");
    let colours: std::collections::BTreeSet<&[u8]> = frames[0].chunks(4).collect();
    assert!(colours.len() > 16, "a drawn scene, not a blank image ({} colours)", colours.len());

    let bad = c2hrl(&["render", policy.to_str().unwrap(), "--out", gif.to_str().unwrap(), "--size", "big"]);
    assert!(!bad.status.success() && text(&bad).contains("WIDTHxHEIGHT"), "{}", text(&bad));
}

#[test]
fn a_report_with_videos_shows_each_method_s_best_seed() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("videos.toml");
    std::fs::write(
        &file,
        "name = \"videos\"\ntasks = [\"swimmer\"]\nmethods = [\"td3\"]\nseeds = [0, 1]\ntotal_steps = 200\n\
         [eval]\nepisodes = 1\nfreq_steps = 100\n[report]\ntables = [\"table1\"]\nvideos = true\n",
    )
    .unwrap();
    let (file, out, report) = (file.to_str().unwrap(), dir.path().join("runs"), dir.path().join("report"));
    assert!(c2hrl(&["run", file, "--out", out.to_str().unwrap()]).status.success());
    let reported =
        c2hrl(&["report", file, "--out", out.to_str().unwrap(), "--dir", report.to_str().unwrap()]);
    assert!(reported.status.success(), "{}", text(&reported));
    let readme = std::fs::read_to_string(report.join("README.md")).unwrap();
    assert!(readme.contains("## Videos") && readme.contains("(video-swimmer-td3.gif)"), "{readme}");
    let (size, frames) = decode(&report.join("video-swimmer-td3.gif"));
    // Swimmer never terminates: 5 s at one frame per 0.04 s step.
    assert_eq!((size, frames.len()), ((320, 240), 125));
}
