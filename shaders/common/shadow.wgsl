// Transmittance towards the light and the environment through all volumes.
// Twin: lumivol_core::shadow (constants generated from it).

// Optical depth from x along unit dir to the last box exit, or until it passes
// tau_stop; each step pre-integrated between its ends' values (volume_step_depth) in
// the volumes the ray crosses, and only those (twin: shadow::shadow_spans). The first
// crossed volume's span and last value are locals, the others' in arrays, looped over
// after it: on llvmpipe a loop and an array cost even where they hold one volume
// (README, "One pipeline per method"). Every loop iteration counts against
// llvmpipe's loop budget (lumivol_render::passes).
fn shadow_depth(x: vec3f, dir: vec3f, sigma_start: f32, tau_stop: f32) -> f32 {
    var n = 0u;
    var slot0 = 0u;
    var span0 = vec2f(0.0);
    var slots: array<u32, MAX_VOLUMES>;
    var spans: array<vec2f, MAX_VOLUMES>;
    var ends: array<vec2f, MAX_VOLUMES>;
    var t_exit = 0.0;
    for (var k = 0u; k < scene.volume_count; k++) {
        let i = ray_box(k, x, dir);
        if i.x < i.y {
            t_exit = max(t_exit, i.y);
            if n == 0u {
                slot0 = k;
                span0 = i;
            } else {
                slots[n - 1u] = k;
                spans[n - 1u] = i;
            }
            n += 1u;
        }
    }
    if n == 0u {
        return 0.0;
    }
    // Apart from the boxes: a fetch in the loop above would run for every volume.
    var end0 = volume_value(slot0, x);
    for (var j = 1u; j < n; j++) {
        ends[j - 1u] = volume_value(slots[j - 1u], x);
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
    while s < t_exit {
        let len = min(h, t_exit - s);
        let seg = vec2f(s, s + len);
        let xe = x + seg.y * dir;
        let b0 = volume_value(slot0, xe);
        tau += volume_step_depth(slot0, x, dir, span0, seg, end0, b0);
        var matter = max(0.0, b0.y);
        end0 = b0;
        for (var j = 1u; j < n; j++) {
            let b = volume_value(slots[j - 1u], xe);
            tau += volume_step_depth(slots[j - 1u], x, dir, spans[j - 1u], seg, ends[j - 1u], b);
            matter = max(matter, b.y);
            ends[j - 1u] = b;
        }
        if tau >= tau_stop {
            return tau;
        }
        var next = s + len;
        // Every crossed volume outside, clipped or in an empty brick at the step's end.
        if matter == 0.0 && scene.empty_space_skipping != 0u {
            let xn = x + next * dir;
            var skip = empty_distance(slot0, xn, dir);
            for (var j = 1u; j < n && skip > 0.0; j++) {
                skip = min(skip, empty_distance(slots[j - 1u], xn, dir));
            }
            next += skip;
        }
        if next <= s {
            break;
        }
        s = next;
        let grow = min(SHADOW_STEP_GROWTH * s, grow_cap);
        let want = min(2.0 * h, select(ds, DIFFUSE_STEP_FACTOR * ds, tau >= TAU_OPAQUE));
        var mu = 0.0;
        if grow > want {
            // The crossed volumes' bound at the longer step's midpoint (crossed_majorant).
            let xm = x + (s + 0.5 * grow) * dir;
            mu = volume_majorant(slot0, xm);
            for (var j = 1u; j < n; j++) {
                mu += volume_majorant(slots[j - 1u], xm);
            }
        }
        h = longer_step(grow, want, mu);
    }
    return tau;
}

fn shadowed_light(x: vec3f, sigma: f32, tau_stop: f32) -> LightSample {
    let tau = shadow_depth(x, scene.light_dir, sigma, tau_stop);
    let around = ambient_occlusion(x);
    return LightSample(transmittance(tau), tau, around.openness, around.open_dir, vec3f(0.0));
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

fn ambient_occlusion(x: vec3f) -> Surroundings {
    if all(scene.ambient == vec3f(0.0)) {
        return Surroundings(1.0, vec3f(0.0), vec3f(0.0));
    }
    return surroundings(x);
}

// Twin: lumivol_core::shadow::Surroundings.
struct Surroundings {
    openness: f32,
    open_dir: vec3f,
    albedo: vec3f,
}

// Loops that break, not segments written out: llvmpipe runs an `if` whose lanes are
// all false anyway, while the loop ends once every lane's ray is opaque.
fn surroundings(x: vec3f) -> Surroundings {
    var open = 0.0;
    var open_dir = vec3f(0.0);
    var met = 0.0;
    var albedo = vec3f(0.0);
    for (var i = 0u; i < AO_DIRECTION_COUNT; i++) {
        let d = AO_DIRECTIONS[i];
        var s = 0.0;
        var tau = 0.0;
        // The transmittance before the segment, as a product: one exp per segment.
        var through = 1.0;
        for (var j = 0u; j < AO_SEGMENT_COUNT; j++) {
            let len = AO_SEGMENTS[j];
            let m = scattering_at(x + (s + 0.5 * len) * d);
            if m.a > 0.0 {
                // The chance that the first collision falls in this segment.
                let across = exp(-m.a * len);
                let first = through * (1.0 - across);
                met += first;
                albedo += m.rgb * (first / m.a);
                through *= across;
            }
            tau += m.a * len;
            if tau >= TAU_OPAQUE {
                break;
            }
            s += len;
        }
        let t = transmittance(tau);
        open += t;
        open_dir += t * d;
    }
    let n = f32(AO_DIRECTION_COUNT);
    return Surroundings(open / n, open_dir / n, select(vec3f(0.0), albedo / met, met > 0.0));
}
