// Transmittance towards the light and the environment through all volumes.
// Twin: lumivol_core::shadow (constants generated from it).

// Each iteration counts against llvmpipe's loop budget (lumivol_render::passes).
fn shadow_depth(x: vec3f, dir: vec3f, sigma_start: f32, tau_stop: f32) -> f32 {
    let t_exit = last_exit(x, dir);
    let ds = scene.shadow_step_mm;
    var h = ds;
    if sigma_start > 0.0 {
        h = min(SHADOW_START_TAU / sigma_start, ds);
    }
    var s = 0.0;
    var tau = 0.0;
    while s < t_exit {
        let len = min(h, t_exit - s);
        let mid = s + 0.5 * len;
        let xi = x + mid * dir;
        let sigma = extinction_at(xi);
        tau += sigma * len;
        if tau >= tau_stop {
            return tau;
        }
        var next = s + len;
        if sigma == 0.0 && scene.empty_space_skipping != 0u {
            next = max(mid + empty_skip(xi, dir), s + len);
        }
        if next <= s {
            break;
        }
        s = next;
        h = min(2.0 * h, ds);
    }
    return tau;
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
