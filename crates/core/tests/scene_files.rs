//! The JSON scene file: relative paths, presets or points, and errors that name the
//! file, the line and column, or the field.

mod common;

use common::*;
use lumivol_core::scene_file::load_scene;

fn setup() -> Scratch {
    let dir = temp_dir("scenes");
    std::fs::create_dir_all(dir.join("vols")).unwrap();
    let h = Header::new([8, 8, 8], 2, 8);
    let bytes: Vec<u8> = (0..512u32).map(|i| (i % 200) as u8).collect();
    write_nifti(&dir.join("vols/a.nii.gz"), &h, &bytes);
    dir
}

#[test]
fn loads_relative_paths_presets_and_points() {
    let dir = setup();
    let text = r#"{
      "volumes": [
        { "path": "vols/a.nii.gz", "transfer_function": "opaque", "window": [10, 150] },
        { "path": "vols/a.nii.gz", "name": "second", "density_scale": 0.5, "visible": false,
          "transfer_function": { "points": [
            { "s": 0.0, "color": [1, 0, 0], "opacity": 0.0 },
            { "s": 1.0, "color": [1, 1, 0], "opacity": 0.5, "scatter": 0.7 } ] } }
      ],
      "light": { "direction": [0, 0, 1], "irradiance": [2, 2, 2] },
      "settings": { "step_mm": 0.25 }
    }"#;
    let p = dir.join("scene.json");
    std::fs::write(&p, text).unwrap();
    let s = load_scene(&p).unwrap();
    assert_eq!(s.volumes.len(), 2);
    assert_eq!(s.volumes[0].window, [10.0, 150.0]);
    assert_eq!(s.volumes[1].name, "second");
    assert!(!s.volumes[1].visible);
    assert_eq!(s.volumes[1].transfer_function.points[1].scatter, 0.7);
    assert_eq!(s.settings.step_mm, 0.25);
    assert_eq!(s.settings.max_scatter_samples, 15, "defaults fill the rest");
    assert_eq!(s.light.irradiance, [2.0; 3]);
}

#[test]
fn errors_name_file_line_column_and_field() {
    let dir = setup();
    let cases = [
        (
            "syntax.json",
            "{\n  \"volumes\": [\n    { \"path\": 3 }\n  ]\n}",
            vec!["syntax.json", "line 3"],
        ),
        (
            "unknown.json",
            "{ \"volumes\": [], \"camra\": {} }",
            vec!["unknown.json", "line 1", "camra"],
        ),
        (
            "missing.json",
            r#"{ "volumes": [ { "path": "vols/none.nii" } ] }"#,
            vec!["none.nii"],
        ),
        (
            "unsorted.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz", "transfer_function": { "points": [
                { "s": 0.5, "color": [1,1,1], "opacity": 0.1 },
                { "s": 0.2, "color": [1,1,1], "opacity": 0.1 } ] } } ] }"#,
            vec![
                "unsorted.json",
                "volumes[0].transfer_function.points[1].s",
                "sorted",
            ],
        ),
        (
            "nan.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz", "window": [5, 5] } ] }"#,
            vec!["nan.json", "volumes[0].window"],
        ),
        (
            "preset.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz", "transfer_function": "glass" } ] }"#,
            vec!["preset.json", "volumes[0].transfer_function", "glass"],
        ),
        (
            "light.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz" } ], "light": { "direction": [0, 0, 0] } }"#,
            vec!["light.json", "light.direction"],
        ),
        (
            "settings.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz" } ], "settings": { "max_scatter_samples": 99 } }"#,
            vec!["settings.json", "settings.max_scatter_samples"],
        ),
        (
            "clip.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz" } ],
                 "clip_planes": [ { "point": [0, 0, 0], "normal": [0, 0, 1] },
                                  { "point": [0, 0, 0], "normal": [0, 0, 0] } ] }"#,
            vec!["clip.json", "clip_planes[1].normal"],
        ),
        (
            "clip_field.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz" } ],
                 "clip_planes": [ { "point": [0, 0, 0], "normal": [0, 0, 1], "offset": 2 } ] }"#,
            vec!["clip_field.json", "offset"],
        ),
        (
            "crop_order.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz",
                 "crop": { "min": [0, 5, 0], "max": [7, 4, 7] } } ] }"#,
            vec!["crop_order.json", "volumes[0].crop.min", "j = 5"],
        ),
        (
            "crop_outside.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz",
                 "crop": { "min": [0, 0, 9], "max": [7, 7, 20] } } ] }"#,
            vec!["crop_outside.json", "volumes[0].crop.min", "keeps no voxel"],
        ),
        (
            "crop_huge.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz",
                 "crop": { "min": [0, 0, 0], "max": [1e9, 7, 7] } } ] }"#,
            vec!["crop_huge.json", "volumes[0].crop.max"],
        ),
        (
            "exposure.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz" } ], "display": { "exposure": 1e9 } }"#,
            vec!["exposure.json", "display.exposure"],
        ),
        (
            "tone.json",
            r#"{ "volumes": [ { "path": "vols/a.nii.gz" } ], "display": { "tone_map": "aces" } }"#,
            vec!["tone.json", "aces", "filmic"],
        ),
        (
            "empty.json",
            r#"{ "volumes": [] }"#,
            vec!["empty.json", "volumes"],
        ),
    ];
    for (name, text, needles) in cases {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let e = load_scene(&p).expect_err(name).to_string();
        for n in needles {
            assert!(e.contains(n), "{name}: {e:?} lacks {n:?}");
        }
    }
}

/// A scene saved and loaded again is the same scene; built-in volumes cannot be saved.
#[test]
fn save_then_load_round_trips() {
    use lumivol_core::scene_file::save_scene;
    let dir = setup();
    let p = dir.join("scene.json");
    std::fs::write(&p, r#"{ "volumes": [ { "path": "vols/a.nii.gz", "transfer_function": "fa" } ], "light": { "direction": [1, 0, 0] } }"#).unwrap();
    let mut s = load_scene(&p).unwrap();
    s.volumes[0].window = [3.0, 90.0];
    s.volumes[0].density_scale = 2.5;
    s.volumes[0].clipped = false;
    let crop = lumivol_core::clip::CropBox::parse("0:1,0,2.5,6,7,5")
        .unwrap()
        .1;
    s.volumes[0].crop = Some(crop);
    s.settings.step_mm = 0.3;
    let plane = lumivol_core::clip::ClipPlane::parse("1,2,3,0,-1,0.5").unwrap();
    s.clip_planes = vec![plane];
    s.display.exposure = -0.75;
    s.display.tone_map = lumivol_core::display::ToneMap::Clamp;
    let out = dir.join("saved.json");
    save_scene(&s, &out).unwrap();
    let back = load_scene(&out).unwrap();
    assert_eq!(back.volumes[0].window, [3.0, 90.0]);
    assert_eq!(back.volumes[0].density_scale, 2.5);
    assert!(!back.volumes[0].clipped);
    assert_eq!(back.volumes[0].crop, Some(crop));
    assert_eq!(back.clip_planes, vec![plane]);
    assert_eq!(back.display, s.display);
    assert_eq!(
        back.volumes[0].transfer_function,
        s.volumes[0].transfer_function
    );
    assert_eq!(back.settings, s.settings);
    assert_eq!(back.camera, s.camera);
    assert_eq!(back.light, s.light);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("\"vols/a.nii.gz\""), "relative path: {text}");

    let demo = lumivol_core::demo::demo_scene("pair").unwrap();
    let e = save_scene(&demo, &dir.join("demo.json"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("built in"), "{e}");
    assert!(!dir.join("demo.json").exists());
}

/// A demo saved with its volumes written out renders exactly as the demo does, for
/// every method: the files keep its voxels, placement, windows, TFs, camera and light.
#[test]
fn a_demo_saved_with_its_volumes_renders_the_same() {
    use lumivol_core::march::{Method, render};
    use lumivol_core::prepared::PreparedScene;
    use lumivol_core::scene_file::save_scene_with_volumes;
    let dir = temp_dir("demo-export");
    let mut demo = lumivol_core::demo::demo_scene("pair").unwrap();
    demo.settings.step_mm = 1.0;
    demo.settings.shadow_step_mm = 2.0;
    let out = dir.join("pair.json");
    save_scene_with_volumes(&demo, &out).unwrap();
    let raws: Vec<String> = std::fs::read_dir(&*dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".raw"))
        .collect();
    assert_eq!(raws.len(), 2, "{raws:?}");
    let back = load_scene(&out).unwrap();
    for (a, b) in demo.volumes.iter().zip(&back.volumes) {
        assert_eq!(a.data.voxels, b.data.voxels);
        assert_eq!(a.data.world_from_index, b.data.world_from_index);
        assert_eq!((a.window, &a.name), (b.window, &b.name));
    }
    let (p, q) = (PreparedScene::new(&demo), PreparedScene::new(&back));
    for &method in Method::ALL {
        let (a, b) = (
            render(&p, method, 24, 16, &|_| {}),
            render(&q, method, 24, 16, &|_| {}),
        );
        assert_eq!(a.pixels, b.pixels, "{}", method.name());
    }
}
