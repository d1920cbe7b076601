// The front-to-back march shared by every method: sample placement, the optical depth
// of steps whose extinction changes, the in-step light attenuation and compositing. Twin: lumivol_core::march. The kernel
// file supplies light_sample and the per-volume source; sample_point (the loop
// over volumes) is generated per volume count by the composer, as are the other loops.

// Twin: lumivol_core::march::StepDepth; `valid` false stands for Rust's None.
struct StepDepth {
    valid: bool,
    tau: f32,
    tau_centre: f32,
    centre: f32,
    cell_mid: f32,
}

fn step_depth(origin: vec3f, dir: vec3f, front: f32, t: f32, sigma_prev: f32, sigma: f32, ratio: f32) -> StepDepth {
    var d: StepDepth;
    d.valid = false;
    let length = t - front;
    if abs(sigma - sigma_prev) * length <= THICK_STEP_TAU {
        return d;
    }
    let h = length / f32(THICK_STEP_CELLS);
    var cum: array<f32, THICK_STEP_CUM>;
    cum[0] = 0.0;
    for (var j = 0u; j < THICK_STEP_CELLS; j++) {
        let x = origin + (front + (f32(j) + 0.5) * h) * dir;
        cum[j + 1u] = cum[j] + extinction_at(x) * h;
    }
    let tau = cum[THICK_STEP_CELLS];
    if tau <= 0.0 {
        // The matter starts behind the last cell's midpoint (or there is none).
        if sigma <= 0.0 {
            return d;
        }
        let face = face_between(origin, dir, t - 0.5 * h, t, 0.0, sigma);
        return StepDepth(true, sigma * (t - face.at), face.depth, face.at, t);
    }
    let median = emission_median(tau, ratio);
    var j = 0u;
    for (; j + 1u < THICK_STEP_CELLS && cum[j + 1u] <= median; j++) {}
    // A face the cells do not resolve, at or before the emission's median.
    var before = sigma_prev;
    for (var f = 0u; f <= j; f++) {
        let sigma_cell = (cum[f + 1u] - cum[f]) / h;
        if sigma_cell * h > FACE_CELL_TAU && before < 0.5 * sigma_cell {
            let mid = front + (f32(f) + 0.5) * h;
            // The bracket starts at the previous cell's midpoint (the front for the first).
            var lo = front;
            var to_lo = 0.0;
            if f > 0u {
                lo = mid - h;
                to_lo = cum[f] - 0.5 * h * before;
            }
            let face = face_between(origin, dir, lo, mid, before, sigma_cell);
            return StepDepth(true, cum[f] + sigma_cell * (mid + 0.5 * h - face.at) + (tau - cum[f + 1u]), to_lo + face.depth, face.at, mid);
        }
        before = sigma_cell;
    }
    let within = clamp((median - cum[j]) / (cum[j + 1u] - cum[j]), 0.0, 1.0);
    return StepDepth(true, tau, median, front + (f32(j) + within) * h, front + (f32(j) + 0.5) * h);
}

// Twin: lumivol_core::march::Face.
struct Face {
    at: f32,
    depth: f32,
}

fn face_between(origin: vec3f, dir: vec3f, lo_in: f32, hi_in: f32, sigma_lo_in: f32, sigma: f32) -> Face {
    var lo = lo_in;
    var hi = hi_in;
    var sigma_lo = sigma_lo_in;
    var depth = 0.0;
    for (var i = 0u; i < ENTRY_MAX_BISECTIONS; i++) {
        if (hi - lo) * sigma <= ENTRY_TAU_TOLERANCE {
            break;
        }
        let mid = 0.5 * (lo + hi);
        let s = extinction_at(origin + mid * dir);
        if s >= 0.5 * sigma {
            hi = mid;
        } else {
            depth += 0.5 * (sigma_lo + s) * (mid - lo);
            lo = mid;
            sigma_lo = s;
        }
    }
    return Face(hi, depth);
}

// Twin: lumivol_core::march::light_ratio; `dom.valid` false stands for None.
fn light_ratio(dom: VolumeSample, dir: vec3f, to_light: vec3f, carry: f32) -> f32 {
    if !METHOD_SHADOWS {
        return 0.0;
    }
    if !dom.valid {
        return max(carry, 0.0);
    }
    return in_step_rate(dom.surfaceness, surface_ratio(dom, dir, to_light), 1.0, carry);
}

// Twin: lumivol_core::march::LinearStep.
struct LinearStep {
    tau: f32,
    tau_centre: f32,
    centre: f32,
}

fn linear_step(a: f32, b: f32, length: f32, ratio: f32) -> LinearStep {
    let tau = 0.5 * (a + b) * length;
    let tau_centre = emission_median(tau, ratio);
    let disc = max(a * a + 2.0 * (b - a) * tau_centre / length, 0.0);
    return LinearStep(tau, tau_centre, min(2.0 * tau_centre / (a + sqrt(disc)), length));
}

fn emission_median(tau: f32, ratio: f32) -> f32 {
    let a = 1.0 + max(ratio, 0.0);
    return -log(0.5 * (1.0 + exp(-a * tau))) / a;
}

// The half-space ratio, or -1 without a usable gradient (Rust: None).
fn surface_ratio(vs: VolumeSample, dir: vec3f, to_light: vec3f) -> f32 {
    let len = length(vs.gradient);
    if len <= GRADIENT_EPS {
        return -1.0;
    }
    return half_space_ratio(-vs.gradient / len, dir, to_light);
}

// The half-space ratio below a face with outward unit normal n.
fn half_space_ratio(n: vec3f, dir: vec3f, to_light: vec3f) -> f32 {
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
    lead: f32,
    ambient: f32,
    light: f32,
}

fn step_shares(sigma: f32, rate: f32, length: f32, lead: f32) -> StepShares {
    let ambient = step_integral(sigma, length);
    var light = ambient;
    if rate != 0.0 {
        light = exp(lead) * step_integral(sigma + rate, length);
    }
    return StepShares(sigma, rate, length, lead, ambient, light);
}

fn emit(vs: VolumeSample, s: Source, shares: StepShares) -> vec3f {
    var e = s.light * shares.light;
    if any(s.ms != vec3f(0.0)) {
        let k = s.ms_rate;
        let ms_share = exp(k * shares.lead) * vec3f(
            step_integral(shares.sigma + k.x * shares.rate, shares.length),
            step_integral(shares.sigma + k.y * shares.rate, shares.length),
            step_integral(shares.sigma + k.z * shares.rate, shares.length),
        );
        e += s.ms * ms_share;
    }
    return vs.material.sigma * (e + s.ambient * shares.ambient);
}

struct Accum {
    radiance: vec3f,
    transmittance: f32,
}

fn composite(acc: ptr<function, Accum>, tau: f32, emitted: vec3f) {
    if tau <= 0.0 {
        return;
    }
    (*acc).radiance += (*acc).transmittance * emitted;
    (*acc).transmittance *= exp(-tau);
}

// Twin: lumivol_core::march::march_ray, resumable: the ray continues from `st` and
// takes at most scene.samples_per_pass samples before it stores where it stopped
// (llvmpipe's loop limit counts per dispatch, so a long ray takes several).
fn march_ray(origin: vec3f, dir: vec3f, jitter: f32, st: ptr<function, MarchState>) {
    if (*st).status == 2u {
        return;
    }
    let span = union_interval(origin, dir);
    entry_faces(origin, dir);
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
        let ps = sample_point(origin, dir, max(t - step, span.x), t, sigma_prev, carry);
        carry = ps.carry;
        composite(&acc, ps.tau, ps.emitted);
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

fn march_pixel(id: vec2u) {
    if id.x >= scene.width || id.y >= scene.height {
        return;
    }
    let i = id.y * scene.width + id.x;
    // A refining frame takes the next seed of this pixel's average, so its jitter is new.
    var avg: PathSum;
    var seed = scene.seed;
    if scene.refining != 0u {
        avg = path_sums[i];
        seed = frame_seed(scene.seed, avg.count);
    }
    let dir = camera_ray_dir(id.x, id.y);
    let jitter = pixel_jitter(seed, id.x, id.y);
    // One dispatch per frame (no sample limit): a fresh ray, and no state to keep.
    let resumable = scene.samples_per_pass != 0xffffffffu;
    var st: MarchState; // zeros: not started
    if resumable {
        st = march_states[i];
    }
    let was_done = st.status == 2u;
    march_ray(scene.cam_origin, dir, jitter, &st);
    if resumable {
        march_states[i] = st;
    }
    var out = vec4f(st.radiance, 1.0 - st.transmittance);
    if scene.refining != 0u {
        // A ray joins the average once, in the dispatch where it ends; one still
        // unfinished after the frame's last dispatch (cut by the driver) never does.
        if !was_done && st.status == 2u {
            avg.sum += out;
            avg.sum2 += out * out;
            avg.count += 1u;
            path_sums[i] = avg;
        }
        if avg.count > 0u {
            out = avg.sum / f32(avg.count);
        }
    }
    textureStore(output, id, encode_output(out));
    if ray_cut {
        atomicAdd(&cut_rays, 1u);
    }
}

// Every kernel's entry point: one thread per pixel in 8×8 workgroups.
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3u) {
    march_pixel(id.xy);
}
