//! `cooptraj mcap` and the output checks of every writing command, end to end: an output that is
//! an input is refused before any work and the input is left as it was; an output that cannot be
//! written (an existing folder, a missing folder) fails before the pass and leaves no temporary
//! file; given cooperative messages `predict` would refuse are refused by `mcap convert` too;
//! `mcap predict` prints how many steps it did not predict, and why.

use std::path::{Path, PathBuf};
use std::process::Output;

#[path = "common/cli.rs"]
mod cli;
use cli::{cooptraj, fixture_dirs};

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Fails with exit status 1 and an error holding every one of `want`.
fn assert_fails(o: &Output, want: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    for w in want {
        assert!(err.contains(w), "wanted {w:?} in: {err}");
    }
}

/// The names in `dir` holding a temporary-file mark (`.tmp`).
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect()
}

/// Scene 1 of the fixtures converted (simulated messages) into `dir/drive.mcap`.
fn drive(dir: &Path) -> PathBuf {
    let (scenes, maps) = fixture_dirs();
    let out = dir.join("drive.mcap");
    let o = cooptraj(&[
        "mcap",
        "convert",
        s(&scenes.join("1.csv")),
        "--maps",
        s(&maps),
        "--theta-gt",
        "1",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let (scenes, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let log = drive(tmp.path());
    let recorded = std::fs::read(&log).unwrap();
    // mcap predict LOG -o LOG, also by another name of the same file.
    let dotted = tmp.path().join(".").join("drive.mcap");
    for out in [&log, &dotted] {
        let o = cooptraj(&["mcap", "predict", s(&log), "--maps", s(&maps), "-o", s(out)]);
        assert_fails(&o, &["-o", "the same file", "drive.mcap"]);
    }
    assert_eq!(std::fs::read(&log).unwrap(), recorded, "the log is intact");

    // mcap convert SCENE -o SCENE; -o a map file; -o the --coop file.
    let scene = tmp.path().join("9.csv");
    std::fs::copy(scenes.join("1.csv"), &scene).unwrap();
    let text = std::fs::read(&scene).unwrap();
    let o = cooptraj(&[
        "mcap",
        "convert",
        s(&scene),
        "--maps",
        s(&maps),
        "-o",
        s(&scene),
    ]);
    assert_fails(&o, &["-o", "the same file", "9.csv"]);
    let local_maps = tmp.path().join("maps");
    std::fs::create_dir(&local_maps).unwrap();
    let map = local_maps.join("pruned_argoverse_MIA_10316_vector_map.xml");
    std::fs::copy(maps.join(map.file_name().unwrap()), &map).unwrap();
    let map_text = std::fs::read(&map).unwrap();
    let o = cooptraj(&[
        "mcap",
        "convert",
        s(&scene),
        "--maps",
        s(&local_maps),
        "-o",
        s(&map),
    ]);
    assert_fails(&o, &["the same file", "vector_map.xml"]);
    let coop = tmp.path().join("coop.json");
    let coop_text = r#"{"format": "cooptraj-coop", "version": 1, "messages": []}"#;
    std::fs::write(&coop, coop_text).unwrap();
    let o = cooptraj(&[
        "mcap",
        "convert",
        s(&scene),
        "--maps",
        s(&maps),
        "--coop",
        s(&coop),
        "-o",
        s(&coop),
    ]);
    assert_fails(&o, &["the same file", "coop.json"]);
    assert_eq!(std::fs::read(&scene).unwrap(), text);
    assert_eq!(std::fs::read(&map).unwrap(), map_text);
    assert_eq!(std::fs::read_to_string(&coop).unwrap(), coop_text);

    // graph SCENE --out SCENE (a scene file named .npz, which graph would write).
    let npz_scene = tmp.path().join("s.npz");
    std::fs::copy(scenes.join("1.csv"), &npz_scene).unwrap();
    let o = cooptraj(&[
        "graph",
        s(&npz_scene),
        "--maps",
        s(&maps),
        "--out",
        s(&npz_scene),
    ]);
    assert_fails(&o, &["--out", "the same file", "s.npz"]);
    assert_eq!(std::fs::read(&npz_scene).unwrap(), text);
    // graph FOLDER --out FOLDER2 where FOLDER2/<scene>.npz is an input (here: the map file).
    let folder = tmp.path().join("scenes");
    std::fs::create_dir(&folder).unwrap();
    std::fs::copy(scenes.join("1.csv"), folder.join("1.csv")).unwrap();
    let out = tmp.path().join("graphs");
    std::fs::create_dir(&out).unwrap();
    std::fs::hard_link(&map, out.join("1.npz")).unwrap();
    let o = cooptraj(&[
        "graph",
        s(&folder),
        "--maps",
        s(&local_maps),
        "--out",
        s(&out),
    ]);
    assert_fails(&o, &["--out", "1.npz", "the same file"]);
    assert_eq!(std::fs::read(&map).unwrap(), map_text);
    assert!(temporaries(tmp.path()).is_empty() && temporaries(&out).is_empty());
}

#[test]
fn an_output_that_cannot_be_written_fails_before_the_pass() {
    let (scenes, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let log = drive(tmp.path());
    let dir = tmp.path().join("existing");
    std::fs::create_dir(&dir).unwrap();
    let t0 = std::time::Instant::now();
    let o = cooptraj(&[
        "mcap",
        "predict",
        s(&log),
        "--maps",
        s(&maps),
        "-o",
        s(&dir),
    ]);
    assert_fails(&o, &["-o", "existing", "is a folder"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).is_empty(),
        "nothing predicted"
    );
    assert!(t0.elapsed().as_secs_f64() < 5.0, "{:?}", t0.elapsed());
    assert_eq!(temporaries(tmp.path()), Vec::<String>::new());
    assert_eq!(temporaries(&dir), Vec::<String>::new());
    let missing = tmp.path().join("nowhere/out.mcap");
    let o = cooptraj(&[
        "mcap",
        "predict",
        s(&log),
        "--maps",
        s(&maps),
        "-o",
        s(&missing),
    ]);
    assert_fails(&o, &["-o", "nowhere", "does not exist"]);
    let o = cooptraj(&[
        "mcap",
        "convert",
        s(&scenes.join("1.csv")),
        "--maps",
        s(&maps),
        "-o",
        s(&dir),
    ]);
    assert_fails(&o, &["-o", "is a folder"]);
    // graph: a folder of scenes into an existing file; a scene into an existing folder.
    let file = tmp.path().join("file");
    std::fs::write(&file, b"").unwrap();
    let o = cooptraj(&["graph", s(&scenes), "--maps", s(&maps), "--out", s(&file)]);
    assert_fails(&o, &["--out", "is a file, not a folder"]);
    let o = cooptraj(&[
        "graph",
        s(&scenes.join("1.csv")),
        "--maps",
        s(&maps),
        "--out",
        s(&dir),
    ]);
    assert_fails(&o, &["--out", "is a folder"]);
    assert_eq!(temporaries(tmp.path()), Vec::<String>::new());
    assert_eq!(temporaries(&dir), Vec::<String>::new());
}

#[test]
fn convert_refuses_the_messages_predict_refuses() {
    let (scenes, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let coop = tmp.path().join("coop.json");
    std::fs::write(
        &coop,
        r#"{"format": "cooptraj-coop", "version": 1, "messages": [
            {"track_id": "nobody", "kind": "path", "points": [[0, 0], [1, 1]]}]}"#,
    )
    .unwrap();
    let scene = scenes.join("1.csv");
    let predict = cooptraj(&[
        "predict",
        s(&scene),
        "--maps",
        s(&maps),
        "--coop",
        s(&coop),
        "--out",
        s(&tmp.path().join("p")),
    ]);
    let out = tmp.path().join("drive.mcap");
    let convert = cooptraj(&[
        "mcap",
        "convert",
        s(&scene),
        "--maps",
        s(&maps),
        "--coop",
        s(&coop),
        "-o",
        s(&out),
    ]);
    let want = "no track \"nobody\" in scene 1";
    assert_fails(&predict, &[want, "coop.json"]);
    assert_fails(&convert, &[want, "coop.json", "1.csv"]);
    assert!(!out.exists());
    assert_eq!(temporaries(tmp.path()), Vec::<String>::new());
}
#[test]
fn predict_prints_the_steps_it_did_not_predict() {
    let (_, maps) = fixture_dirs();
    let tmp = tempfile::tempdir().unwrap();
    let log = drive(tmp.path());
    let out = tmp.path().join("out.mcap");
    let o = cooptraj(&[
        "mcap",
        "predict",
        s(&log),
        "--maps",
        s(&maps),
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // A 50-step scene: steps 19..49 predicted, its first 19 steps lack 2 s of history.
    assert!(stdout.contains("31 steps predicted"), "{stdout}");
    assert!(
        stdout.contains(
            "not predicted: 19 steps (history < 2 s: 19 at the log's start, 0 after a gap \
             > 0.15 s, 0 after the time went back; no AGENT: 0)"
        ),
        "{stdout}"
    );
    assert!(
        stdout.contains("cooperative messages left out of a step: "),
        "{stdout}"
    );
}
