// Transmittance towards the light and the environment through all volumes.
// Twin: lumivol_core::shadow (constants generated from it).

// The volumes the shadow ray crosses: slot, kept interval along the ray and value at
// the last point (shadow::ShadowSpan). Private, not locals of shadow_depth: WGSL zeroes
// a function's arrays at every call, and these hold MAX_VOLUMES entries.
var<private> crossed_slots: array<u32, MAX_VOLUMES>;
var<private> crossed_spans: array<vec2f, MAX_VOLUMES>;
var<private> crossed_ends: array<vec2f, MAX_VOLUMES>;

// Optical depth from x along unit dir to the last box exit, or until it passes
// tau_stop; each step pre-integrated between its ends' values (volume_step_depth) in
// the volumes the ray crosses, and only those (twin: shadow::shadow_spans). Each step
// visits them in one loop that also finds how far they are all empty, and the longer
// step's bound in one more: on llvmpipe every loop costs at least one pass, even one
// with nothing to do (README, "One pipeline per method"), and every pass counts against
// its loop budget (lumivol_render::passes).
//
// dir is the light's (scene.light_dir): the boxes tested are those of the volumes that
// x's cell of the world grid lists towards the light, which hold every one it crosses.
fn shadow_depth(x: vec3f, dir: vec3f, sigma_start: f32, tau_stop: f32) -> f32 {
    var slots = volumes_toward_light(x);
    if all(slots == vec2u(0u)) {
        return 0.0;
    }
    var n = 0u;
    var t_exit = 0.0;
    loop {
        let k = pop_slot(&slots);
        let i = ray_box(k, x, dir);
        if i.x < i.y {
            t_exit = max(t_exit, i.y);
            // In order of entry, so that a step visits the volumes it has entered and
            // no others (one pass for a volume already in order).
            var m = n;
            if m > 0u && crossed_spans[m - 1u].x > i.x {
                loop {
                    crossed_slots[m] = crossed_slots[m - 1u];
                    crossed_spans[m] = crossed_spans[m - 1u];
                    m -= 1u;
                    if m == 0u || crossed_spans[m - 1u].x <= i.x {
                        break;
                    }
                }
            }
            crossed_slots[m] = k;
            crossed_spans[m] = i;
            n += 1u;
        }
        if all(slots == vec2u(0u)) {
            break;
        }
    }
    if n == 0u {
        return 0.0;
    }
    // Apart from the boxes: a fetch in the loop above would run for every volume.
    var j = 0u;
    loop {
        crossed_ends[j] = volume_value(crossed_slots[j], x);
        j += 1u;
        if j >= n {
            break;
        }
    }
    let ds = scene.shadow_step_mm;
    var h = ds;
    if sigma_start > 0.0 {
        h = min(SHADOW_START_TAU / sigma_start, ds);
    }
    // The longest a grown step may be: fixed for the scene, so found once per ray.
    let grow_cap = min(DIFFUSE_STEP_FACTOR * ds, segment_length());
    var s = 0.0;
    var tau = 0.0;
    var first = 0u;
    // t_exit > 0 = s: the test is at the bottom.
    loop {
        let len = min(h, t_exit - s);
        let seg = vec2f(s, s + len);
        let xe = x + seg.y * dir;
        var matter = 0.0;
        // How far every crossed volume is empty from xe (crossed_empty_skip), found
        // with the values: the skip needs it only where none holds matter, so a
        // volume with matter at xe asks nothing (on llvmpipe the `if` runs anyway).
        // The loop visits the volumes from `first` that the ray has entered by xe; one
        // it has not entered is empty up to its entry, and the first of them (in order
        // of entry) bounds the skip; one left behind holds nothing along the step.
        var skip = BIG;
        j = first;
        if crossed_spans[j].x < seg.y {
            loop {
                let slot = crossed_slots[j];
                let b = volume_value(slot, xe);
                tau += volume_step_depth(slot, x, dir, crossed_spans[j], seg, crossed_ends[j], b);
                matter = max(matter, b.y);
                if b.y <= 0.0 {
                    skip = min(skip, empty_distance(slot, xe, dir));
                }
                crossed_ends[j] = b;
                j += 1u;
                if j >= n || crossed_spans[j].x >= seg.y {
                    break;
                }
            }
        }
        if j < n {
            skip = min(skip, crossed_spans[j].x - seg.y);
        }
        // The first volume left behind by the step's end is visited no more (one per
        // step: the others left behind cost a pass each until then, and add nothing).
        if first + 1u < n && crossed_spans[first].y <= seg.y {
            first += 1u;
        }
        if tau >= tau_stop {
            return tau;
        }
        var next = s + len;
        // Every crossed volume outside, clipped or in an empty brick at the step's end.
        if matter == 0.0 && scene.empty_space_skipping != 0u {
            next += skip;
        }
        if next <= s {
            break;
        }
        s = next;
        if s >= t_exit {
            break;
        }
        let grow = min(SHADOW_STEP_GROWTH * s, grow_cap);
        let want = min(2.0 * h, select(ds, DIFFUSE_STEP_FACTOR * ds, tau >= TAU_OPAQUE));
        var mu = 0.0;
        if grow > want {
            // The crossed volumes' bound at the longer step's midpoint (crossed_majorant).
            let xm = x + (s + 0.5 * grow) * dir;
            j = 0u;
            loop {
                mu += volume_majorant(crossed_slots[j], xm);
                j += 1u;
                if j >= n {
                    break;
                }
            }
        }
        h = longer_step(grow, want, mu);
    }
    return tau;
}

fn shadowed_light(x: vec3f, sigma: f32, tau_stop: f32) -> LightSample {
    let tau = shadow_depth(x, scene.light_dir, sigma, tau_stop);
    let around = ambient_occlusion(x, sigma);
    return LightSample(transmittance(tau), tau, around.openness, around.open_dir, vec3f(0.0), around.transmittance);
}

// Twin: shadow::longer_step. The shadow ray's next step: h, or the longer grow where
// the crossed volumes' extinction bound mu at its midpoint allows SHADOW_STEP_TAU.
fn longer_step(grow: f32, h: f32, mu: f32) -> f32 {
    if grow <= h {
        return h;
    }
    if mu * grow <= SHADOW_STEP_TAU {
        return grow;
    }
    return min(max(h, SHADOW_STEP_TAU / mu), grow);
}

fn transmittance(tau: f32) -> f32 {
    return select(exp(-tau), 0.0, tau >= TAU_OPAQUE);
}

fn ambient_occlusion(x: vec3f, sigma: f32) -> Surroundings {
    if all(scene.ambient == vec3f(0.0)) {
        return Surroundings(1.0, vec3f(0.0), vec3f(0.0), AO_OPEN);
    }
    return surroundings(x, sigma, AO_DIRECTION_COUNT);
}

// Twin: lumivol_core::shadow::Surroundings.
struct Surroundings {
    openness: f32,
    open_dir: vec3f,
    albedo: vec3f,
    transmittance: array<f32, AO_DIRECTION_COUNT>,
}

// Loops that break, not segments written out: llvmpipe runs an `if` whose lanes are
// all false anyway, while the loop ends once every lane's ray is opaque. Tested at the
// bottom, as every loop here (traversal.wgsl).
// The first `count` directions (at least AO_SERIES_COUNT, whose mean and first moment
// L2's series take).
fn surroundings(x: vec3f, sigma: f32, count_in: u32) -> Surroundings {
    var open = 0.0;
    var open_dir = vec3f(0.0);
    var met = 0.0;
    var albedo = vec3f(0.0);
    var each = AO_OPEN;
    let first = ao_first_segment(sigma);
    let count = clamp(count_in, AO_SERIES_COUNT, AO_DIRECTION_COUNT);
    var i = 0u;
    loop {
        let d = AO_DIRECTIONS[i];
        let series = i < AO_SERIES_COUNT;
        var s = 0.0;
        var tau = 0.0;
        // The transmittance before the segment, as a product: one exp per segment.
        var through = 1.0;
        var len = first;
        var j = 0u;
        // Past the last box exit every segment would find nothing.
        let exit = last_exit(x, d);
        loop {
            if s >= exit {
                break;
            }
            let len_here = min(len, AO_REACH_MM - s);
            let m = scattering_at(x + (s + 0.5 * len_here) * d);
            if m.a > 0.0 && series {
                // The chance that the first collision falls in this segment.
                let across = exp(-m.a * len_here);
                let first_hit = through * (1.0 - across);
                met += first_hit;
                albedo += m.rgb * (first_hit / m.a);
                through *= across;
            }
            tau += m.a * len_here;
            s += len_here;
            len *= 2.0;
            j += 1u;
            if tau >= TAU_OPAQUE || s >= AO_REACH_MM || s >= exit || j >= AO_MAX_SEGMENTS {
                break;
            }
        }
        let t = transmittance(tau);
        each[i] = t;
        if series {
            open += t;
            open_dir += t * d;
        }
        i += 1u;
        if i >= count {
            break;
        }
    }
    let n = f32(AO_SERIES_COUNT);
    return Surroundings(open / n, open_dir / n, select(vec3f(0.0), albedo / met, met > 0.0), each);
}

// Twin: shadow::ao_first_segment. SHADOW_START_TAU/sigma within the segment bounds.
fn ao_first_segment(sigma: f32) -> f32 {
    if sigma > 0.0 {
        return clamp(SHADOW_START_TAU / sigma, AO_MIN_FIRST_SEGMENT_MM, AO_FIRST_SEGMENT_MM);
    }
    return AO_FIRST_SEGMENT_MM;
}
