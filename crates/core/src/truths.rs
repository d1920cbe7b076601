//! The speed–accuracy study's scenes and their path-traced ground truths, cached on
//! disk by everything that shapes the image, so that `lumivol study` and the
//! `accuracy_probe` example share one set of truths.

use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::demo::{MNI_T1_STEP_WINDOW, demo_scene, tf_pairs};
use crate::error::Result;
use crate::image::Image;
use crate::load::load_volume;
use crate::path::{PathImage, PathSettings, render_path};
use crate::prepared::PreparedScene;
use crate::scene::{Scene, SceneVolume};

/// The head CT under `data` (the shared data folder), if it is there.
pub fn ct_path(data: &Path) -> PathBuf {
    data.join("ct/ct_cranium.nii.gz")
}

/// The study's scenes for the group names `synthetic` (the demo pair), `mni` (the MNI
/// T1 + FA pair under each of the paper's four TF pairs, `mni-T1` … `mni-T4`, the T1
/// windowed to [`MNI_T1_STEP_WINDOW`]; in `mni-T2` the T1's near half is cut away, see
/// [`open_t1`]) and `ct` (the head CT with its automatic preset,
/// from `data`; left out when the file is missing), in the order given.
pub fn study_scenes(groups: &[String], data: &Path) -> Result<Vec<(String, Scene)>> {
    let mut out = Vec::new();
    for group in groups {
        match group.as_str() {
            "synthetic" => out.push(("synthetic".to_string(), demo_scene("pair")?)),
            "mni" => {
                let base = crate::demo::mni_pair()?;
                for (label, a, b) in tf_pairs() {
                    let mut s = base.clone();
                    s.volumes[0].transfer_function = a;
                    s.volumes[1].transfer_function = b;
                    s.volumes[0].window = MNI_T1_STEP_WINDOW;
                    if label.starts_with("T2") {
                        open_t1(&mut s);
                    }
                    out.push((format!("mni-{}", &label[..2]), s));
                }
            }
            "ct" => {
                let p = ct_path(data);
                if p.exists() {
                    let mut v = SceneVolume::new_auto(Arc::new(load_volume(&p)?));
                    v.source = Some(p);
                    out.push(("ct".to_string(), Scene::with_auto_camera(vec![v])));
                }
            }
            other => {
                return Err(crate::error::Error::invalid(
                    "--scenes",
                    format!("unknown scene {other:?}; use synthetic, mni, ct"),
                ));
            }
        }
    }
    Ok(out)
}

/// Cuts away the T1's near half (the poster's Figure 2) by a plane through the view's
/// centre facing away from the camera; the FA stays whole, so its tracts show in front
/// of the cut T1 instead of hidden inside it.
fn open_t1(scene: &mut Scene) {
    let target = glam::Vec3::from(scene.camera.target);
    let away = (target - glam::Vec3::from(scene.camera.position)).normalize();
    scene.clip_planes = vec![crate::clip::ClipPlane::new(target, away)];
    scene.volumes[1].clipped = false;
}

/// A cache key for a ground truth: the scene's appearance, camera, light, settings, the
/// image size, the samples per pixel and the path depth.
pub fn truth_key(scene: &Scene, (w, h): (u32, u32), spp: u32, depth: u32) -> u64 {
    let mut hs = DefaultHasher::new();
    for v in &scene.volumes {
        format!(
            "{}{:?}{:?}{:?}{}{}",
            v.name, v.data.dims, v.window, v.transfer_function, v.density_scale, v.visible
        )
        .hash(&mut hs);
    }
    // Clip planes and crops change the truth; hashed only when present, so the keys of
    // uncut scenes (and their caches) stay as they were.
    let crops: Vec<_> = scene.volumes.iter().map(|v| v.crop).collect();
    if crops.iter().any(Option::is_some) {
        format!("{crops:?}").hash(&mut hs);
    }
    if !scene.clip_planes.is_empty() {
        let cut: Vec<bool> = scene.volumes.iter().map(|v| v.clipped).collect();
        format!("{:?}{cut:?}", scene.clip_planes).hash(&mut hs);
    }
    format!(
        "{:?}{:?}{:?}{w}{h}{spp}{depth}",
        scene.camera, scene.light, scene.settings
    )
    .hash(&mut hs);
    hs.finish()
}

/// The path-traced truth of scene `name` at `size` with `spp` paths per pixel and
/// `max_depth` bounces (0: all orders, 1: single scattering), by the CPU tracer: read
/// from `cache` when a run with the same key left it there, else rendered (`progress`
/// gets the rows done) and written there as two EXRs, the mean and its per-pixel
/// standard error.
pub fn cached_truth(
    scene: &Scene,
    name: &str,
    settings: PathSettings,
    size: (u32, u32),
    cache: &Path,
    progress: &(dyn Fn(u32) + Sync),
) -> Result<PathImage> {
    let render = || {
        let prepared = PreparedScene::new(scene);
        let image = render_path(&prepared, settings, size.0, size.1, progress);
        Ok((image, "cpu".to_string()))
    };
    let truth = cached_truth_by(scene, name, settings, size, cache, render)?;
    Ok(truth.image)
}

/// A ground truth and what rendered it.
pub struct CachedTruth {
    /// Mean and per-pixel standard error.
    pub image: PathImage,
    /// The tracer that rendered it, as `render` named it when it ran (`cpu`, `gpu`):
    /// a truth read from the cache keeps the label it was written with (`cpu` for caches
    /// written before the label was kept, when only the CPU tracer rendered truths).
    pub backend: String,
}

/// [`cached_truth`] with the tracer the caller picks: `render` renders the truth when
/// the cache has none and names the tracer that did, which is kept beside the EXRs.
/// Both tracers draw from the same distribution, so a truth in the cache serves
/// whichever is asked for.
pub fn cached_truth_by<E: From<crate::error::Error>>(
    scene: &Scene,
    name: &str,
    settings: PathSettings,
    size: (u32, u32),
    cache: &Path,
    render: impl FnOnce() -> std::result::Result<(PathImage, String), E>,
) -> std::result::Result<CachedTruth, E> {
    let (spp, depth) = (settings.spp, settings.max_depth);
    let k = truth_key(scene, size, spp, depth);
    let with = |ext: &str| cache.join(format!("{name}-depth{depth}-{k:016x}{ext}"));
    let (mean_path, err_path, by_path) = (with(".exr"), with("-stderr.exr"), with(".backend"));
    if mean_path.exists() && err_path.exists() {
        let backend = match std::fs::read_to_string(&by_path) {
            Ok(b) => b.trim().to_string(),
            Err(_) => "cpu".to_string(),
        };
        let image = PathImage {
            mean: Image::load_exr(&mean_path)?,
            std_err: Image::load_exr(&err_path)?,
        };
        return Ok(CachedTruth { image, backend });
    }
    let (image, backend) = render()?;
    let io = |p: &Path, e| crate::error::Error::io(p, e);
    std::fs::create_dir_all(cache).map_err(|e| io(cache, e))?;
    // The label first: a truth counts as cached only once both EXRs are there.
    std::fs::write(&by_path, &backend).map_err(|e| io(&by_path, e))?;
    image.mean.save(&mean_path)?;
    image.std_err.save(&err_path)?;
    Ok(CachedTruth { image, backend })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A truth rendered once keeps the name of its tracer beside its EXRs: a cache hit
    /// returns it without rendering, a cache without the name is the CPU's (written
    /// before names were kept), and a cache missing an EXR is rendered again.
    #[test]
    fn cached_truths_keep_their_tracer() {
        let dir = std::env::temp_dir().join(format!("lumivol-truths-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let scene = demo_scene("pair").unwrap();
        let settings = PathSettings {
            spp: 4,
            max_depth: 0,
        };
        let mut mean = Image::new(4, 3);
        mean.pixels[5] = [0.25, 0.5, 1.0, 1.0];
        let fake = PathImage {
            mean: mean.clone(),
            std_err: Image::new(4, 3),
        };
        let get = |render: &dyn Fn() -> (PathImage, String)| {
            cached_truth_by::<crate::error::Error>(&scene, "s", settings, (4, 3), &dir, || {
                Ok(render())
            })
            .unwrap()
        };
        let first = get(&|| (fake.clone(), "gpu".into()));
        assert_eq!((first.backend.as_str(), &first.image.mean), ("gpu", &mean));
        let hit = get(&|| panic!("a cached truth is not rendered again"));
        assert_eq!((hit.backend.as_str(), &hit.image.mean), ("gpu", &mean));
        let files: Vec<PathBuf> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        assert_eq!(files.len(), 3, "{files:?}");
        let named = |ext: &str| files.iter().find(|f| f.to_string_lossy().ends_with(ext));
        std::fs::remove_file(named(".backend").unwrap()).unwrap();
        assert_eq!(get(&|| panic!("cached")).backend, "cpu");
        std::fs::remove_file(named("-stderr.exr").unwrap()).unwrap();
        assert_eq!(get(&|| (fake.clone(), "cpu".into())).backend, "cpu");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// The study's T2 shows both volumes: its plane passes through the view's centre and
    /// faces away from the camera, cutting the T1 and not the FA; no other scene is cut.
    #[test]
    fn only_mni_t2_is_cut_and_only_its_t1() {
        let scenes = study_scenes(&["mni".to_string()], Path::new("none")).unwrap();
        for (name, scene) in &scenes {
            if name != "mni-T2" {
                assert!(scene.clip_planes.is_empty(), "{name}");
                continue;
            }
            let [plane] = scene.clip_planes.as_slice() else {
                panic!("mni-T2 has {} planes", scene.clip_planes.len());
            };
            assert!(scene.volumes[0].clipped && !scene.volumes[1].clipped);
            let (eye, target) = (
                glam::Vec3::from(scene.camera.position),
                glam::Vec3::from(scene.camera.target),
            );
            let e = plane.equation();
            let distance = |x: glam::Vec3| e.dot(x.extend(1.0));
            assert!(distance(target).abs() < 1e-3);
            assert!(distance(eye) < 0.0, "the camera's side is cut away");
        }
    }
}
