//! The `stats` and `export` commands end to end, on a finished run and on
//! a run stopped at a checkpoint.

use crate::common::readers::{read_nhdr, read_npy, read_vtk};
use crate::common::{EXPORT_SCENE as SCENE, engine, s, tempdir, text, voxpack};

#[test]
fn stats_and_export_commands_on_a_finished_run() {
    let dir = tempdir();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.path().join("out");
    let o = voxpack(&["run", s(&scene), "--out", s(&out), "--quiet", "-j", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let summary = std::fs::read(out.join("summary.json")).unwrap();

    // stats recomputes the same summary the run wrote.
    let o = voxpack(&["stats", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    let t = text(&o);
    for want in [
        "packing fraction (solid voxels / voxels): box ",
        "bulk region x 3:67, y 0:26, z 3:",
        "species ball: ",
        "species brick: ",
        "roughness Sq ",
        "coordination number mean ",
        " in the box, ",
    ] {
        assert!(t.contains(want), "{want}: {t}");
    }
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);

    // A given bulk region, printed; --no-write leaves the folder alone.
    let o = voxpack(&["stats", s(&out), "--bulk", "10:60,:,5:15", "--no-write"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("bulk region x 10:60, y 0:26, z 5:15 (x given, y periodic, z given"),
        "{}",
        text(&o)
    );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), summary);
    // --no-write reads the box through a private map: the same summary as
    // the one written, the box file untouched.
    let bits = std::fs::read(out.join("box.bits")).unwrap();
    let mtime = std::fs::metadata(out.join("box.bits"))
        .unwrap()
        .modified()
        .unwrap();
    let o = voxpack(&["stats", s(&out), "--no-write", "--json"]);
    assert!(o.status.success(), "{}", text(&o));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut written: serde_json::Value = serde_json::from_slice(&summary).unwrap();
    let mut printed = printed["summary"].clone();
    for v in [&mut written, &mut printed] {
        v.as_object_mut().unwrap().remove("provenance");
    }
    assert_eq!(printed, written);
    assert_eq!(std::fs::read(out.join("box.bits")).unwrap(), bits);
    assert_eq!(
        std::fs::metadata(out.join("box.bits"))
            .unwrap()
            .modified()
            .unwrap(),
        mtime
    );
    let o = voxpack(&["stats", s(&out), "--bulk-margin", "2"]);
    assert!(o.status.success());
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["bed"]["bulk_margin"], 2);
    assert_eq!(v["bed"]["bulk"]["x"], serde_json::json!([2, 68]));

    // Bad options: one line naming the option and the value; exit code 1.
    for (args, want) in [
        (
            vec!["--bulk", "0:80,:,:"],
            "x range 0:80 ends past the box (nx = 70",
        ),
        (vec!["--bulk", "1:2"], "`1:2`: 1 part(s)"),
        (
            vec!["--memory-mib", "0"],
            "`--memory-mib`: 0.0 MiB is too small",
        ),
    ] {
        let mut a = vec!["stats", s(&out)];
        a.extend(args);
        let o = voxpack(&a);
        assert_eq!(o.status.code(), Some(1), "{}", text(&o));
        assert!(text(&o).contains(want), "{want}: {}", text(&o));
    }
    let o = voxpack(&["stats", s(&dir.path().join("nothing"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("is not a folder"), "{}", text(&o));

    // export: labels of a region as npy and raw; read back.
    let o = voxpack(&[
        "export",
        s(&out),
        "--format",
        "npy,raw",
        "--data",
        "labels",
        "--region",
        "0:20,:,0:10",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let npy = out.join("labels_x0-20_y0-26_z0-10.npy");
    assert!(text(&o).contains(s(&npy)), "{}", text(&o));
    let a = read_npy(&npy);
    assert_eq!(a.size, [20, 26, 10]);
    assert_eq!(read_nhdr(&out.join("labels_x0-20_y0-26_z0-10.nhdr")), a);
    // The whole box as occupancy, to a stem of one's own.
    let stem = dir.path().join("vol");
    let o = voxpack(&[
        "export",
        s(&out),
        "--format",
        "raw,npy,vtk",
        "--out",
        s(&stem),
        "--memory-mib",
        "1",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let occ = read_npy(&dir.path().join("vol.npy"));
    assert_eq!(occ.size, [70, 26, 40]);
    assert_eq!(read_vtk(&dir.path().join("vol.vtk")), occ);
    let bits = std::fs::read(out.join("box.bits")).unwrap();
    let ones: u64 = bits.iter().map(|b| b.count_ones() as u64).sum();
    assert_eq!(occ.values.iter().map(|&v| v as u64).sum::<u64>(), ones);
    // Again: refused, nothing replaced.
    let o = voxpack(&["export", s(&out), "--out", s(&stem), "--format", "npy"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("vol.npy: exists already"), "{}", text(&o));
    // A volume request that is refused writes the particle files of the
    // same command neither.
    let both = dir.path().join("both");
    let o = voxpack(&[
        "export",
        s(&out),
        "--out",
        s(&both),
        "--format",
        "xyz,npy,npy-xyz",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(text(&o).contains("npy and npy-xyz"), "{}", text(&o));
    assert!(!dir.path().join("both.xyz").exists());
    let o = voxpack(&["export", s(&out), "--region", "0:20,0:30,:"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        text(&o).contains("y range 0:30 ends past the box (ny = 26"),
        "{}",
        text(&o)
    );
}

#[test]
fn stats_of_a_run_stopped_at_a_checkpoint() {
    use voxpack::checkpoint::{self, FileSum, RunMeta};
    let dir = tempdir();
    let out = dir.path().join("run");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("scene.toml"), SCENE).unwrap();
    let mut engine = engine(SCENE);
    for _ in 0..30 {
        engine.step_once();
    }
    assert!(engine.stop_reason().is_none() && engine.waiting() > 0);
    let meta = RunMeta {
        settle_rule: true,
        slab_limit: None,
        scene_file: FileSum {
            file: "scene.toml".into(),
            bytes: SCENE.len() as u64,
            crc32: checkpoint::crc32(SCENE.as_bytes()),
        },
        shape_files: Vec::new(),
        wall_seconds: 0.25,
        checkpoints: 0,
        builds: Vec::new(),
        last_box: None,
        box_patchable: true,
    };
    checkpoint::save(&out, &mut engine, &meta, checkpoint::BoxWrite::Full).unwrap();
    let o = voxpack(&["stats", s(&out)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("step 30 (not finished"), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(v["stop"]["kind"], "running");
    assert_eq!(v["steps"], 30);
    assert_eq!(v["wall_seconds"], 0.25);
    assert!(v["threads"].is_null());
    let n = engine.particles().len() as u64;
    assert_eq!(v["particles"]["inserted"].as_u64().unwrap(), n);
    assert_eq!(v["particles"]["waiting"].as_u64().unwrap(), 120 - n);
    assert_eq!(
        v["particles"]["settled"].as_u64().unwrap()
            + v["particles"]["still_moving"].as_u64().unwrap(),
        n
    );
    // The run goes on from the same checkpoint afterwards.
    let o = voxpack(&["resume", s(&out), "-q", "-j", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_ne!(v["stop"]["kind"], "running");
}

#[test]
fn stats_writes_the_height_map_as_asked() {
    let dir = tempdir();
    let scene = dir.path().join("scene.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.path().join("out");
    let o = voxpack(&["run", s(&scene), "--out", s(&out), "--quiet", "-j", "1"]);
    assert!(o.status.success(), "{}", text(&o));
    // A small box: the CSV, as always.
    let csv = std::fs::read_to_string(out.join("heightmap.csv")).unwrap();
    let rows: Vec<Vec<u32>> = csv
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    let (ny, nx) = (rows.len(), rows[0].len());
    assert!(!out.join("heightmap.npy").exists());

    // npy: the same heights, row y = 0 first, as bytes (nz = 40).
    std::fs::remove_file(out.join("heightmap.csv")).unwrap();
    let o = voxpack(&["stats", s(&out), "--heightmap", "npy"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!out.join("heightmap.csv").exists());
    let b = std::fs::read(out.join("heightmap.npy")).unwrap();
    let len = u16::from_le_bytes([b[8], b[9]]) as usize;
    let head = std::str::from_utf8(&b[10..10 + len]).unwrap();
    assert!(head.contains("'descr': '|u1'"), "{head}");
    assert!(head.contains(&format!("'shape': ({ny}, {nx})")), "{head}");
    let values: Vec<u32> = b[10 + len..].iter().map(|&v| v as u32).collect();
    assert_eq!(values, rows.concat());

    // none: no data file; the picture still.
    std::fs::remove_file(out.join("heightmap.npy")).unwrap();
    let o = voxpack(&["stats", s(&out), "--heightmap", "none"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!out.join("heightmap.csv").exists() && !out.join("heightmap.npy").exists());
    assert!(out.join("heightmap.png").exists());
    let o = voxpack(&["stats", s(&out), "--heightmap", "tsv"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}
