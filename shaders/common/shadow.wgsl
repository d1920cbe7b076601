// Transmittance towards the light and the environment through all volumes.
// Twin: lumivol_core::shadow (constants generated from it).

// A shadow ray's march state: distance along it, the sub-step to take next and the
// optical depth so far; `done` once it has left the last box or passed tau_stop.
struct ShadowMarch {
    s: f32,
    h: f32,
    tau: f32,
    done: bool,
}

// One sub-step of lumivol_core::shadow::shadow_depth's loop.
fn shadow_substep(m: ptr<function, ShadowMarch>, x: vec3f, dir: vec3f, t_exit: f32, tau_stop: f32) {
    if (*m).done || (*m).s >= t_exit {
        (*m).done = true;
        return;
    }
    let len = min((*m).h, t_exit - (*m).s);
    let mid = (*m).s + 0.5 * len;
    let xi = x + mid * dir;
    let sigma = extinction_at(xi);
    (*m).tau += sigma * len;
    if (*m).tau >= tau_stop {
        (*m).done = true;
        return;
    }
    var next = (*m).s + len;
    if sigma == 0.0 && scene.empty_space_skipping != 0u {
        next = max(mid + empty_skip(xi, dir), (*m).s + len);
    }
    if next <= (*m).s {
        (*m).done = true;
        return;
    }
    (*m).s = next;
    (*m).h = min(2.0 * (*m).h, scene.shadow_step_mm);
}

// Twin: lumivol_core::shadow::shadow_depth. Its loop iterations count against llvmpipe's
// budget of 65535 per invocation (lumivol_render::passes bounds them per dispatch).
fn shadow_depth(x: vec3f, dir: vec3f, sigma_start: f32, tau_stop: f32) -> f32 {
    let t_exit = last_exit(x, dir);
    let ds = scene.shadow_step_mm;
    var m = ShadowMarch(0.0, ds, 0.0, false);
    if sigma_start > 0.0 {
        m.h = min(SHADOW_START_TAU / sigma_start, ds);
    }
    loop {
        shadow_substep(&m, x, dir, t_exit, tau_stop);
        if m.done {
            break;
        }
    }
    return m.tau;
}

fn shadowed_light(x: vec3f, sigma: f32, tau_stop: f32) -> LightSample {
    let tau = shadow_depth(x, scene.light_dir, sigma, tau_stop);
    return LightSample(transmittance(tau), tau, ambient_occlusion(x));
}

fn transmittance(tau: f32) -> f32 {
    return select(exp(-tau), 0.0, tau >= TAU_OPAQUE);
}

// A loop that breaks, not segments written out: llvmpipe runs an `if` whose lanes are
// all false anyway, while the loop ends once every lane's ray is opaque.
fn occlusion_depth(x: vec3f, dir: vec3f) -> f32 {
    var s = 0.0;
    var tau = 0.0;
    for (var i = 0u; i < AO_SEGMENT_COUNT; i++) {
        let len = AO_SEGMENTS[i];
        tau += extinction_at(x + (s + 0.5 * len) * dir) * len;
        if tau >= TAU_OPAQUE {
            break;
        }
        s += len;
    }
    return tau;
}

fn ambient_occlusion(x: vec3f) -> f32 {
    if all(scene.ambient == vec3f(0.0)) {
        return 1.0;
    }
    var open = 0.0;
    for (var i = 0u; i < AO_DIRECTION_COUNT; i++) {
        open += transmittance(occlusion_depth(x, AO_DIRECTIONS[i]));
    }
    return open / f32(AO_DIRECTION_COUNT);
}
