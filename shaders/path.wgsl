// The path tracer on the GPU. Twin: lumivol_core::path.
// Free flights by delta tracking through the summed extinction of all volumes under
// their majorant grids, a volume picked by its share of the extinction at each real
// collision, ratio-tracked next-event estimation, BRDF or HG bounces by the same split,
// max_depth, Russian roulette and the environment on escape. One path per pixel and
// dispatch, added to the pixel's running sums (path_sums), whose mean goes out.
#import constants
#import bindings
#import rng
#import math
#import image
#import display
#import phase
#import shading
#import camera
#import pool
#import volume
#import prepared
#import clip
#import transfer
#import majorant
#import gradient
#import world_grid
#import traversal
#import sample
#import output

// Twin: path::free_flight: the distance to the first real collision along the ray,
// or -1 when it leaves every box. A loop the driver ended early marks the path cut.
fn free_flight(origin: vec3f, dir: vec3f, rng: ptr<function, Rng>) -> f32 {
    let span = union_interval(origin, dir);
    if !(span.x < span.y) {
        return -1.0;
    }
    let seg = segment_length();
    var t = span.x;
    loop {
        if t >= span.y {
            break;
        }
        let end = min(t + seg, span.y);
        let mu = majorant_at(origin + 0.5 * (t + end) * dir);
        if mu > 0.0 {
            loop {
                t -= log(1.0 - next_f32(rng)) / mu;
                if t >= end {
                    break;
                }
                if next_f32(rng) * mu < extinction_at(origin + t * dir) {
                    return t;
                }
            }
            ray_cut = ray_cut || t < end;
        }
        t = end;
    }
    ray_cut = ray_cut || t < span.y;
    return -1.0;
}

// Twin: path::ratio_tracking: the transmittance from x along unit dir to the last box
// exit, unbiased; Russian roulette once it is small.
fn ratio_tracking(x: vec3f, dir: vec3f, rng: ptr<function, Rng>) -> f32 {
    let t1 = last_exit(x, dir);
    let seg = segment_length();
    var tr = 1.0;
    var t = 0.0;
    loop {
        if t >= t1 {
            break;
        }
        let end = min(t + seg, t1);
        let mu = majorant_at(x + 0.5 * (t + end) * dir);
        if mu > 0.0 {
            var s = t;
            loop {
                s -= log(1.0 - next_f32(rng)) / mu;
                if s >= end {
                    break;
                }
                tr *= max(1.0 - extinction_at(x + s * dir) / mu, 0.0);
                if tr < 0.05 {
                    if next_f32(rng) < 0.5 {
                        return 0.0;
                    }
                    tr *= 2.0;
                }
            }
            ray_cut = ray_cut || s < end;
        }
        t = end;
    }
    ray_cut = ray_cut || t < t1;
    return tr;
}

// Twin: path::pick_volume: a volume with matter at x, picked with probability its
// share of the summed extinction; -1 where there is none.
// Private, not a local: WGSL zeroes a function's arrays at every call.
var<private> pick_sigmas: array<f32, MAX_VOLUMES>;

fn pick_volume(x: vec3f, rng: ptr<function, Rng>) -> i32 {
    var total = 0.0;
    // The volumes of x's cell, in slot order: the others have no extinction there, and
    // the twin's walk passes them without a change.
    let here = volumes_at(x);
    if all(here == vec2u(0u)) {
        return -1;
    }
    var slots = here;
    loop {
        let k = pop_slot(&slots);
        pick_sigmas[k] = volume_extinction(k, x);
        total += pick_sigmas[k];
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    if total <= 0.0 {
        return -1;
    }
    var u = next_f32(rng) * total;
    var last = -1;
    slots = here;
    loop {
        let k = pop_slot(&slots);
        if pick_sigmas[k] > 0.0 {
            last = i32(k);
        }
        if u < pick_sigmas[k] {
            return i32(k);
        }
        u -= pick_sigmas[k];
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    // Rounding left u past the sum: the last volume with matter.
    return last;
}

// The sample of the picked volume (none for -1).
fn sample_picked(slot: i32, x: vec3f) -> VolumeSample {
    if slot < 0 {
        var none: VolumeSample;
        none.valid = false;
        return none;
    }
    return sample_volume(u32(slot), x);
}

// A new direction after a collision and its throughput weight f·cos/pdf.
struct Bounce {
    dir: vec3f,
    weight: f32,
}

// Twin: path::bounce: with probability p_surface a cosine-sampled reflection about n,
// else an HG sample about the incoming direction.
fn bounce(dir: vec3f, n: vec3f, p_surface: f32, g: f32, ks: f32, q: f32, rng: ptr<function, Rng>) -> Bounce {
    let u = next_f32(rng);
    let u1 = next_f32(rng);
    let u2 = next_f32(rng);
    if u < p_surface {
        let r = sqrt(u1);
        let phi = 2.0 * PI * u2;
        let tb = orthonormal_basis(n);
        let wi = normalize(r * cos(phi) * tb[0] + r * sin(phi) * tb[1] + sqrt(max(1.0 - u1, 0.0)) * n);
        let hv = wi - dir;
        let hl = length(hv);
        let h = select(vec3f(0.0), hv / hl, hl > 0.0);
        let nh = max(dot(n, h), 0.0);
        return Bounce(wi, (1.0 - ks) + ks * (q + 8.0) / 8.0 * pow(nh, q));
    }
    return Bounce(hg_sample(dir, g, u1, u2), 1.0);
}

// One path's radiance and whether the primary ray collided.
struct PathResult {
    radiance: vec3f,
    hit: bool,
}

// Twin: path::trace_path.
fn trace_path(origin_in: vec3f, dir_in: vec3f, max_depth: u32, rng: ptr<function, Rng>) -> PathResult {
    var origin = origin_in;
    var dir = dir_in;
    var throughput = vec3f(1.0);
    var radiance = vec3f(0.0);
    var depth = 0u;
    loop {
        let t = free_flight(origin, dir, rng);
        if t < 0.0 {
            if depth > 0u {
                radiance += throughput * scene.ambient;
            }
            return PathResult(radiance, depth > 0u);
        }
        let x = origin + t * dir;
        // No volume (extinction vanished between tracking and picking): pass through.
        let vs = sample_picked(pick_volume(x, rng), x);
        if !vs.valid {
            origin = x;
            continue;
        }
        depth += 1u;
        throughput *= vs.material.albedo;
        let to_eye = -dir;
        let n = facing_normal(vs.gradient, to_eye);
        var p_surface = 0.0;
        if any(n != vec3f(0.0)) {
            p_surface = phase_split(vs.surfaceness, vs.material.scatter);
        }
        // Next-event estimation: the directional light through every volume.
        let t_light = ratio_tracking(x, scene.light_dir, rng);
        if t_light > 0.0 {
            let f = shade_response(n, to_eye, scene.light_dir, p_surface, scene.hg_g, scene.specular, scene.shininess);
            radiance += throughput * scene.irradiance * (t_light * f);
        }
        let b = bounce(dir, n, p_surface, scene.hg_g, scene.specular, scene.shininess, rng);
        throughput *= b.weight;
        origin = x;
        dir = b.dir;
        if max_depth > 0u && depth >= max_depth {
            // The last bounce only looks for the environment.
            let t_env = ratio_tracking(x, dir, rng);
            radiance += throughput * scene.ambient * t_env;
            return PathResult(radiance, true);
        }
        if depth >= ROULETTE_DEPTH {
            let q = min(max(throughput.x, max(throughput.y, throughput.z)), 0.95);
            if q <= 0.0 || next_f32(rng) >= q {
                return PathResult(radiance, true);
            }
            throughput /= q;
        }
        if all(throughput == vec3f(0.0)) {
            return PathResult(radiance, true);
        }
    }
    // Only a driver's loop limit gets here.
    ray_cut = true;
    return PathResult(radiance, depth > 0u);
}

// One more path for a pixel: sample index = the pixel's count so far, so k dispatches
// trace the streams 0..k of path::pixel_estimate.
fn path_pixel(id: vec2u) {
    if id.x >= scene.width || id.y >= scene.height {
        return;
    }
    let i = id.y * scene.width + id.x;
    var acc = path_sums[i];
    var rng = path_stream(scene.seed, i, acc.count);
    let r = trace_path(scene.cam_origin, camera_ray_dir(id.x, id.y), scene.max_depth, &rng);
    let v = vec4f(r.radiance, select(0.0, 1.0, r.hit));
    acc.sum += v;
    acc.sum2 += v * v;
    acc.count += 1u;
    path_sums[i] = acc;
    textureStore(output, id, encode_output(acc.sum / f32(acc.count)));
    if ray_cut {
        atomicAdd(&cut_rays, 1u);
    }
}

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3u) {
    path_pixel(id.xy);
}
