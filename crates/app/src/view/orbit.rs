//! `lumivol view --orbit N`: what the viewer itself costs the CPU per frame while the
//! camera orbits (and, with `--edit`, while a transfer function is dragged as well).
//!
//! The clock that matters is the UI thread's own CPU time: on a software GPU
//! (lavapipe) the frame's compute runs on the driver's worker threads, and wall time
//! would mostly measure them.

use std::time::Instant;

use serde_json::json;

use super::state::ViewerState;

/// One degree of yaw per frame, about what a slow mouse drag gives.
const YAW_PER_FRAME: f32 = std::f32::consts::PI / 180.0;

/// Frames left out at the start: the first frame builds the scene and compiles the
/// kernels, the next ones settle the drag's resolution.
pub const WARMUP_FRAMES: usize = 5;

/// The viewer's cost in one frame.
#[derive(Clone, Copy, Debug, Default)]
struct FrameCost {
    /// UI-thread CPU time from this frame's start to the next one's: all the viewer's
    /// own work (input, panels, `set_scene`, encoding, egui's painting, presenting).
    frame_cpu_ms: f64,
    /// Wall time from this frame's start to the next one's (includes the GPU's work
    /// where the UI thread waits for it).
    frame_wall_ms: f64,
    /// UI-thread CPU time inside the app's update: input, panels, `set_scene`, the
    /// frame's command encoding and submission.
    update_cpu_ms: f64,
    /// Wall time of `Renderer::set_scene`.
    set_scene_ms: f64,
    /// Volumes whose tables `set_scene` built.
    tables_built: usize,
}

/// Drives the camera and records each frame's cost.
pub struct OrbitProbe {
    frames: usize,
    edit: bool,
    costs: Vec<FrameCost>,
    /// This frame's start (wall, thread CPU ms) and its cost so far.
    open: Option<(Instant, f64, FrameCost)>,
    gpu_ms: Vec<f64>,
    /// The GPU time last taken into `gpu_ms`: the timer's reading stays shown until a
    /// new frame replaces it, and each reading counts once.
    last_gpu: Option<(f64, u32, u32)>,
}

impl OrbitProbe {
    /// Orbits for `frames` measured frames after the warm-up; `edit` also changes the
    /// selected volume's transfer function every frame.
    pub fn new(frames: u32, edit: bool) -> Self {
        OrbitProbe {
            frames: frames as usize,
            edit,
            costs: Vec::new(),
            open: None,
            gpu_ms: Vec::new(),
            last_gpu: None,
        }
    }

    /// Starts a frame: closes the last one and moves the camera (and the transfer
    /// function) as a drag would.
    pub fn begin(&mut self, state: &mut ViewerState) {
        let now = (Instant::now(), thread_cpu_ms());
        if let Some((t, cpu, mut cost)) = self.open.take() {
            cost.frame_wall_ms = (now.0 - t).as_secs_f64() * 1e3;
            cost.frame_cpu_ms = now.1 - cpu;
            self.costs.push(cost);
        }
        self.open = Some((now.0, now.1, FrameCost::default()));
        state.scene.camera.orbit(YAW_PER_FRAME, 0.0);
        if self.edit {
            self.drag_point(state);
        }
        state.touch();
    }

    /// Moves the selected volume's most opaque transfer-function point up and down by
    /// 2 % on alternate frames, as a point dragged to and fro.
    fn drag_point(&self, state: &mut ViewerState) {
        let Some(v) = state.scene.volumes.get_mut(state.selected) else {
            return;
        };
        let k = if self.costs.len().is_multiple_of(2) {
            0.98
        } else {
            1.0 / 0.98
        };
        let points = v.transfer_function.points.iter_mut();
        if let Some(p) = points.max_by(|a, b| a.opacity.total_cmp(&b.opacity)) {
            p.opacity = (p.opacity * k).clamp(0.0, 1.0);
        }
    }

    /// Records `set_scene`'s wall time and the tables it built.
    pub fn uploaded(&mut self, ms: f64, tables_built: usize) {
        if let Some((_, _, cost)) = &mut self.open {
            cost.set_scene_ms += ms;
            cost.tables_built += tables_built;
        }
    }

    /// Ends the app's update of this frame, given the last GPU frame time the viewer
    /// shows (ms, and the size it was rendered at): a new reading is counted.
    pub fn updated(&mut self, gpu: Option<(f64, u32, u32)>) {
        if let Some((_, cpu, cost)) = &mut self.open {
            cost.update_cpu_ms = thread_cpu_ms() - *cpu;
        }
        if gpu != self.last_gpu {
            self.last_gpu = gpu;
            if self.costs.len() >= WARMUP_FRAMES {
                self.gpu_ms.extend(gpu.map(|g| g.0));
            }
        }
    }

    /// Whether every measured frame is in.
    pub fn done(&self) -> bool {
        self.costs.len() >= WARMUP_FRAMES + self.frames
    }

    /// The measured frames' costs as one JSON object: the nearest-rank median, 90th
    /// percentile and maximum of each time, in ms.
    pub fn report(&self, method: &str, render_size: Option<[u32; 2]>) -> serde_json::Value {
        let kept = &self.costs[WARMUP_FRAMES.min(self.costs.len())..];
        let stats = |f: fn(&FrameCost) -> f64| summary(kept.iter().map(f).collect());
        json!({
            "orbit_frames": kept.len(),
            "edit": self.edit,
            "method": method,
            "render_size": render_size,
            "frame_cpu_ms": stats(|c| c.frame_cpu_ms),
            "update_cpu_ms": stats(|c| c.update_cpu_ms),
            "set_scene_ms": stats(|c| c.set_scene_ms),
            "frame_wall_ms": stats(|c| c.frame_wall_ms),
            "gpu_frame_ms": summary(self.gpu_ms.clone()),
            "tables_built": kept.iter().map(|c| c.tables_built).sum::<usize>(),
        })
    }
}

/// The nearest-rank median and 90th percentile (the value at rank `round(q·(n − 1))`)
/// and the maximum of `v` (null when empty).
fn summary(mut v: Vec<f64>) -> serde_json::Value {
    if v.is_empty() {
        return serde_json::Value::Null;
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    json!({ "median": at(0.5), "p90": at(0.9), "max": at(1.0) })
}

/// This thread's CPU time in ms (user + system), or 0 where the platform has no
/// per-thread clock.
fn thread_cpu_ms() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: `ts` is a valid, writable timespec for the call's duration.
        let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
        if rc == 0 {
            return ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6;
        }
    }
    0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn the_thread_clock_counts_work_not_sleep() {
        let t0 = thread_cpu_ms();
        std::thread::sleep(std::time::Duration::from_millis(30));
        let slept = thread_cpu_ms() - t0;
        assert!(slept < 10.0, "sleeping 30 ms cost {slept} ms of CPU");
        // Work until the clock has counted 20 ms (a loaded machine only makes it slower).
        let (t1, start) = (thread_cpu_ms(), Instant::now());
        let mut x = 0u64;
        while thread_cpu_ms() - t1 < 20.0 {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
            assert!(
                start.elapsed().as_secs() < 20,
                "the thread clock does not advance"
            );
        }
    }

    #[test]
    fn summary_gives_median_p90_and_max() {
        let s = summary((1..=10).map(f64::from).collect());
        assert_eq!(s["median"], 6.0);
        assert_eq!(s["p90"], 9.0);
        assert_eq!(s["max"], 10.0);
        assert!(summary(Vec::new()).is_null());
    }
}
