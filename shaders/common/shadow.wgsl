// Transmittance towards the light and the environment through all volumes.
// Twin: lumivol_core::shadow (constants generated from it).

// shadow_depth is generated per volume count (lumivol_render::shader, `loops`).

fn shadowed_light(x: vec3f, sigma: f32, tau_stop: f32) -> LightSample {
    let tau = shadow_depth(x, scene.light_dir, sigma, tau_stop);
    let around = ambient_occlusion(x);
    return LightSample(transmittance(tau), tau, around.openness, around.open_dir, vec3f(0.0));
}

// The shadow ray's next step from s mm: h, or up to SHADOW_STEP_GROWTH·s (at most cap:
// DIFFUSE_STEP_FACTOR shadow steps and the majorant segment) far from the start, where
// the extinction bound at the longer step's midpoint allows SHADOW_STEP_TAU.
// Twin: shadow::longer_step.
fn longer_step(x: vec3f, dir: vec3f, s: f32, h: f32, cap: f32) -> f32 {
    let grow = min(SHADOW_STEP_GROWTH * s, cap);
    if grow <= h {
        return h;
    }
    let mu = majorant_at(x + (s + 0.5 * grow) * dir);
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
