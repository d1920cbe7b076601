// The front-to-back march shared by every method: sample placement, the optical depth
// of steps whose extinction changes, the in-step light attenuation and compositing.
// Twin: lumivol_core::march. The kernel file supplies light_sample and the per-volume
// source.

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
    var c = 0u;
    loop {
        let x = origin + (front + (f32(c) + 0.5) * h) * dir;
        cum[c + 1u] = cum[c] + extinction_at(x) * h;
        c += 1u;
        if c >= THICK_STEP_CELLS {
            break;
        }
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
    var f = 0u;
    loop {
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
        f += 1u;
        if f > j {
            break;
        }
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
    var i = 0u;
    if (hi - lo) * sigma <= ENTRY_TAU_TOLERANCE {
        return Face(hi, depth);
    }
    loop {
        let mid = 0.5 * (lo + hi);
        let s = extinction_at(origin + mid * dir);
        if s >= 0.5 * sigma {
            hi = mid;
        } else {
            depth += 0.5 * (sigma_lo + s) * (mid - lo);
            lo = mid;
            sigma_lo = s;
        }
        i += 1u;
        if i >= ENTRY_MAX_BISECTIONS || (hi - lo) * sigma <= ENTRY_TAU_TOLERANCE {
            break;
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
    let n = outward_normal(vs);
    if n.w <= 0.0 {
        return -1.0;
    }
    return half_space_ratio(n.xyz, dir, to_light);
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

// Every volume sampled at one point: the summed extinction (per mm), the sample of the
// volume with the most extinction (the first of equals) and the other volumes with
// matter there. Twin: lumivol_core::march::gather (with dominant), which keeps every
// sample; the kernel keeps one and samples the others again where it shades them, in
// a loop over their set, so that no lane pays for a volume without matter.
struct Gathered {
    sigma: f32,
    dom: VolumeSample,
    dom_slot: u32,
    others: vec2u,
}

fn gather(x: vec3f) -> Gathered {
    var g: Gathered;
    g.dom.valid = false;
    // The volumes of x's cell of the world grid, in slot order: the others hold nothing.
    var slots = volumes_at(x);
    if all(slots == vec2u(0u)) {
        return g;
    }
    loop {
        let k = pop_slot(&slots);
        let vs = sample_material(k, x);
        if vs.valid {
            g.sigma += vs.material.sigma;
            if !g.dom.valid || vs.material.sigma > g.dom.material.sigma {
                if g.dom.valid {
                    g.others = with_slot(g.others, g.dom_slot);
                }
                g.dom = vs;
                g.dom_slot = k;
            } else {
                g.others = with_slot(g.others, k);
            }
        }
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    return g;
}

// The dominant volume's gradient and surfaceness at x, for the shadowed methods (gather
// samples materials only; Phong asks no gradient of it). The twin keeps every
// volume's gradient in march::gather (GPU_ONLY in lumivol_render::shader).
fn with_gradient(g: Gathered, x: vec3f) -> Gathered {
    var out = g;
    if METHOD_SHADOWS && g.dom.valid {
        var dom = g.dom;
        regradient(g.dom_slot, x, &dom);
        out.dom = dom;
    }
    return out;
}

// Twin: march::cut_face. The first face entered in [front, t) whose volume has matter
// at t (gathered in g) and right behind the face; the normal of the one with the most
// extinction at t. (t, normal), t = BIG for none.
fn cut_face(origin: vec3f, dir: vec3f, front: f32, t: f32, sigma_prev: f32, g: Gathered) -> vec4f {
    // The candidates first, by their faces alone: the loop below then makes one pass
    // per candidate, and one (llvmpipe's, with every lane off) where none is.
    var entered = vec2u(0u);
    // No face in [front, t): one pass at most (entry_faces keeps the faces' range).
    let may_cut = front <= face_range.y && t > face_range.x;
    if may_cut {
        var k = 0u;
        loop {
            if faces[k].x >= front && faces[k].x < t {
                entered = with_slot(entered, k);
            }
            k += 1u;
            if k >= scene.volume_count {
                break;
            }
        }
    }
    let with_matter = with_slot(g.others, g.dom_slot);
    entered &= select(vec2u(0u), with_matter, g.dom.valid);
    var cut_t = BIG;
    var cut_sigma = 0.0;
    var cut_normal = vec3f(0.0);
    var found = false;
    let x = origin + t * dir;
    if any(entered != vec2u(0u)) {
        loop {
            let k = pop_slot(&entered);
            if volume_extinction(k, origin + (faces[k].x + CUT_PROBE_MM) * dir) > 0.0 {
                cut_t = min(cut_t, faces[k].x);
                let sigma = volume_extinction(k, x);
                if !found || sigma > cut_sigma {
                    cut_sigma = sigma;
                    cut_normal = faces[k].yzw;
                }
                found = true;
            }
            if all(entered == vec2u(0u)) {
                break;
            }
        }
    }
    if found {
        // Matter in front of the face, seen at the front and just in front of it.
        let gap = cut_t - front;
        let before = extinction_at(origin + (cut_t - CUT_PROBE_MM) * dir);
        if gap > 0.0 && (sigma_prev * gap > THICK_STEP_TAU || before * gap > THICK_STEP_TAU) {
            found = false;
        }
    }
    return select(vec4f(BIG, 0.0, 0.0, 0.0), vec4f(cut_t, cut_normal), found);
}

// One primary sample at t of the step [front_in, t]: march::shade_step and the gather
// before it. The step's light is taken where its emission is centred (xl), and the
// matter shaded where the extinction is certainly positive (x).
fn sample_point(origin: vec3f, dir: vec3f, front_in: f32, t: f32, sigma_prev_in: f32, carry: f32) -> PointSample {
    var front = front_in;
    var sigma_prev = sigma_prev_in;
    var x = origin + t * dir;
    var g = gather(x);
    let sigma_t = g.sigma;
    let empty = PointSample(sigma_t, vec3f(0.0), 0.0, carry);
    if sigma_t <= 0.0 && sigma_prev <= 0.0 {
        return empty;
    }
    var length = t - front;
    // A step that enters matter at a cut starts there, with the matter behind it, and
    // attenuates the light as the cut's half-space does (march::shade_step).
    let face = cut_face(origin, dir, front, t, sigma_prev, g);
    let cut_found = face.x < BIG;
    var cut = 0.0;
    if cut_found {
        front = face.x;
        sigma_prev = extinction_at(origin + (face.x + CUT_PROBE_MM) * dir);
        length = t - front;
        cut = half_space_ratio(face.yzw, dir, scene.light_dir);
    }
    let cut_lit = METHOD_SHADOWS && cut_found;
    let carry_in = select(carry, cut, cut_lit);
    // Only the shadowed methods' in-step light asks for the dominant volume's gradient,
    // and not at a cut, which gives it its own: gather leaves every gradient out.
    var graded = false;
    var hint = cut;
    if !cut_lit {
        g = with_gradient(g, x);
        graded = true;
        hint = light_ratio(g.dom, dir, scene.light_dir, carry_in);
    }
    let depth = step_depth(origin, dir, front, t, sigma_prev, sigma_t, hint);
    var xl: vec3f;
    var tau: f32;
    var lead_tau: f32;
    if !depth.valid {
        let r = linear_step(sigma_prev, sigma_t, length, hint);
        xl = origin + (front + r.centre) * dir;
        tau = r.tau;
        lead_tau = r.tau_centre;
        // An optically thick step emits near its front, and a step that leaves matter
        // holds it only there: shade it there.
        if tau > THICK_STEP_TAU || sigma_t <= 0.0 {
            let gl = gather(xl);
            if gl.sigma > 0.0 {
                x = xl;
                g = gl;
                graded = false;
            } else {
                lead_tau = 0.0;
            }
        }
    } else {
        x = origin + depth.centre * dir;
        g = gather(x);
        graded = false;
        xl = x;
        tau = depth.tau;
        lead_tau = depth.tau_centre;
        // The centre fell in front of the matter in its cell: its light is the light
        // at the matter's face, and the matter is shaded in the cell.
        if g.sigma <= 0.0 {
            x = origin + depth.cell_mid * dir;
            g = gather(x);
            lead_tau = 0.0;
        }
    }
    let sigma = g.sigma;
    if sigma <= 0.0 || tau <= 0.0 {
        return empty;
    }
    if !graded && !cut_lit {
        g = with_gradient(g, x);
    }
    let sigma_step = tau / length;
    var light = light_sample(xl, sigma);
    var rate = 0.0;
    var next_carry = carry_in;
    if METHOD_SHADOWS && g.dom.valid {
        let ratio = surface_ratio(g.dom, dir, scene.light_dir);
        rate = select(in_step_rate(g.dom.surfaceness, ratio, sigma_step, carry_in), sigma_step * cut, cut_lit);
        let entering = depth.valid && sigma_prev * length <= THICK_STEP_TAU;
        if entering && ratio >= 0.0 && !cut_lit {
            next_carry = ratio;
        }
    }
    let shares = step_shares(sigma_step, rate, length, min(rate / sigma_step * lead_tau, MAX_LEAD));
    if METHOD_SHADOWS && any(scene.ambient != vec3f(0.0)) {
        if cut_lit {
            light = fade_ambient(light, face.yzw, 1.0, dir, shares, lead_tau);
        } else if g.dom.valid {
            let n = outward_normal(g.dom);
            if n.w > 0.0 {
                light = fade_ambient(light, n.xyz, g.dom.surfaceness, dir, shares, lead_tau);
            }
        }
    }
    // Every volume with matter at x, the dominant one sampled again with the others:
    // one pass of the loop per volume, where a pass apart for the dominant one would
    // cost llvmpipe an empty pass over the others' loop.
    var emitted = vec3f(0.0);
    var with_matter = with_slot(g.others, g.dom_slot);
    if g.dom.valid {
        loop {
            let k = pop_slot(&with_matter);
            let vs = sample_volume(k, x);
            emitted += emit(vs, source(k, x, vs, -dir, light), shares);
            if all(with_matter == vec2u(0u)) {
                break;
            }
        }
    }
    return PointSample(sigma_t, emitted * (sigma_step / sigma), tau, next_carry);
}

// Twin: march::fade_ambient. Each direction's transmittance of the environment, taken
// rtau optical depths into the step, faded over the step as the half-space below the
// outward normal n (weight w: the surfaceness, 1 at a cut) would.
fn fade_ambient(light: LightSample, n: vec3f, w: f32, dir: vec3f, shares: StepShares, rtau: f32) -> LightSample {
    var out = light;
    let per_unfaded = 1.0 / shares.ambient;
    var k = 0u;
    loop {
        let r = w * half_space_ratio(n, dir, AO_DIRECTIONS[k]);
        if r > 0.0 && out.ambient[k] > 0.0 {
            let lead = min(r * rtau, MAX_LEAD);
            out.ambient[k] *= exp(lead) * step_integral(shares.sigma * (1.0 + r), shares.length) * per_unfaded;
        }
        k += 1u;
        if k >= AO_DIRECTION_COUNT {
            break;
        }
    }
    return out;
}

// Twin: march::outward_normal. (−∇s/|∇s|, 1), or w = 0 without a usable gradient.
fn outward_normal(vs: VolumeSample) -> vec4f {
    let len = length(vs.gradient);
    if len > GRADIENT_EPS {
        return vec4f(-vs.gradient / len, 1.0);
    }
    return vec4f(0.0);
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
