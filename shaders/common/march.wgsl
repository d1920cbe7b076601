// The front-to-back march shared by every method: sample placement, the step's front,
// the in-step light attenuation and compositing. Twin: lumivol_core::march. The kernel
// file supplies light_sample and the per-volume source; sample_point (the loop
// over volumes) is generated per volume count by the composer, as are the other loops.

fn shade_sample(vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    let n = facing_normal(vs.gradient, to_eye);
    let p = phase_split(vs.surfaceness, vs.material.scatter);
    let r = shade_response(n, to_eye, scene.light_dir, p, scene.hg_g, scene.specular, scene.shininess);
    var s: Source;
    s.light = vs.material.albedo * scene.irradiance * (light.transmittance * r);
    s.ms = vec3f(0.0);
    s.ms_rate = vec3f(0.0);
    s.ambient = vs.material.albedo * scene.ambient * light.occlusion;
    return s;
}

fn step_front(origin: vec3f, dir: vec3f, front_min: f32, t: f32, sigma: f32, sigma_prev: f32) -> f32 {
    if sigma * (t - front_min) <= THICK_STEP_TAU || sigma_prev >= 0.5 * sigma {
        return front_min;
    }
    var lo = front_min;
    var hi = t;
    for (var i = 0u; i < ENTRY_MAX_BISECTIONS; i++) {
        if (hi - lo) * sigma <= ENTRY_TAU_TOLERANCE {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if extinction_at(origin + mid * dir) >= 0.5 * sigma {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return 0.5 * (lo + hi);
}

// The half-space ratio, or -1 without a usable gradient (Rust: None).
fn surface_ratio(vs: VolumeSample, dir: vec3f, to_light: vec3f) -> f32 {
    let len = length(vs.gradient);
    if len <= GRADIENT_EPS {
        return -1.0;
    }
    let n = -vs.gradient / len;
    let into = -dot(dir, n);
    let lit = dot(n, to_light);
    return select(min(into / max(lit, GRAZING_COSINE), MAX_RATE_RATIO), 0.0, into <= 0.0 || lit <= 0.0);
}

// `ratio` < 0 stands for Rust's None.
fn in_step_rate(surfaceness: f32, ratio: f32, sigma: f32, fallback: f32) -> f32 {
    let m = surfaceness;
    let r = select(ratio, fallback, ratio < 0.0);
    return max(sigma * (m * r + (1.0 - m) * fallback), 0.0);
}

// The volume with the larger extinction of two samples (an invalid one never wins).
fn dominant(a: VolumeSample, b: VolumeSample) -> VolumeSample {
    if b.valid && (!a.valid || b.material.sigma > a.material.sigma) {
        return b;
    }
    return a;
}

// Twin: lumivol_core::march::StepShares.
struct StepShares {
    sigma: f32,
    rate: f32,
    length: f32,
    ambient: f32,
    light: f32,
}

fn step_shares(sigma: f32, rate: f32, length: f32) -> StepShares {
    let ambient = step_integral(sigma, length);
    var light = ambient;
    if rate != 0.0 {
        light = step_integral(sigma + rate, length);
    }
    return StepShares(sigma, rate, length, ambient, light);
}

fn emit(vs: VolumeSample, s: Source, shares: StepShares) -> vec3f {
    var e = s.light * shares.light;
    if any(s.ms != vec3f(0.0)) {
        let ms_share = vec3f(
            step_integral(shares.sigma + s.ms_rate.x * shares.rate, shares.length),
            step_integral(shares.sigma + s.ms_rate.y * shares.rate, shares.length),
            step_integral(shares.sigma + s.ms_rate.z * shares.rate, shares.length),
        );
        e += s.ms * ms_share;
    }
    return vs.material.sigma * (e + s.ambient * shares.ambient);
}

struct Accum {
    radiance: vec3f,
    transmittance: f32,
}

fn composite(acc: ptr<function, Accum>, sigma: f32, emitted: vec3f, length: f32) {
    if sigma <= 0.0 {
        return;
    }
    (*acc).radiance += (*acc).transmittance * emitted;
    (*acc).transmittance *= exp(-sigma * length);
}

// Twin: lumivol_core::march::march_ray, resumable: the ray continues from `st` and
// takes at most scene.samples_per_pass samples before it stores where it stopped
// (llvmpipe's loop limit counts per dispatch, so a long ray takes several).
fn march_ray(origin: vec3f, dir: vec3f, jitter: f32, st: ptr<function, MarchState>) {
    if (*st).status == 2u {
        return;
    }
    let span = union_interval(origin, dir);
    if (*st).status == 0u {
        *st = MarchState(vec3f(0.0), 1.0, 0.0, -dot(dir, scene.light_dir), 0u, 1u);
        if !(span.x < span.y) {
            (*st).status = 2u;
            return;
        }
    }
    let step = scene.step_mm;
    var acc = Accum((*st).radiance, (*st).transmittance);
    var sigma_prev = (*st).sigma_prev;
    var carry = (*st).carry;
    var k = (*st).k;
    var taken = 0u;
    // Set where the loop ends by one of its own tests, not by a driver's loop limit.
    var stopped = false;
    loop {
        let t = span.x + (f32(k) + jitter) * step;
        if t > span.y || acc.transmittance < scene.early_termination {
            (*st).status = 2u;
            stopped = true;
            break;
        }
        if taken >= scene.samples_per_pass {
            stopped = true;
            break;
        }
        taken += 1u;
        let ps = sample_point(origin, dir, t, max(t - step, span.x), sigma_prev, carry);
        carry = ps.carry;
        composite(&acc, ps.sigma, ps.emitted, ps.length);
        // Only an empty sample asks how far the emptiness reaches.
        if ps.sigma == 0.0 && scene.empty_space_skipping != 0u {
            k = next_sample(k, span.x, t + empty_skip(origin + t * dir, dir), span.y, jitter, step);
        } else {
            k += 1u;
        }
        sigma_prev = ps.sigma;
    }
    ray_cut = !stopped;
    (*st).radiance = acc.radiance;
    (*st).transmittance = acc.transmittance;
    (*st).sigma_prev = sigma_prev;
    (*st).carry = carry;
    (*st).k = k;
}

// Twin: lumivol_core::camera::CameraFrame::ray.
fn camera_ray_dir(x: u32, y: u32) -> vec3f {
    let w = f32(scene.width);
    let h = f32(scene.height);
    let aspect = w / h;
    let u = ((f32(x) + 0.5) / w * 2.0 - 1.0) * scene.tan_half_fov * aspect;
    let v = (1.0 - (f32(y) + 0.5) / h * 2.0) * scene.tan_half_fov;
    return normalize(scene.cam_forward + u * scene.cam_right + v * scene.cam_up);
}

fn march_pixel(id: vec2u) {
    if id.x >= scene.width || id.y >= scene.height {
        return;
    }
    let dir = camera_ray_dir(id.x, id.y);
    let jitter = pixel_jitter(scene.seed, id.x, id.y);
    // One dispatch per frame (no sample limit): a fresh ray, and no state to keep.
    let resumable = scene.samples_per_pass != 0xffffffffu;
    let i = id.y * scene.width + id.x;
    var st: MarchState; // zeros: not started
    if resumable {
        st = march_states[i];
    }
    march_ray(scene.cam_origin, dir, jitter, &st);
    if resumable {
        march_states[i] = st;
    }
    textureStore(output, id, encode_output(vec4f(st.radiance, 1.0 - st.transmittance)));
    if ray_cut {
        atomicAdd(&cut_rays, 1u);
    }
}

// Every kernel's entry point: one thread per pixel in 8×8 workgroups.
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3u) {
    march_pixel(id.xy);
}
