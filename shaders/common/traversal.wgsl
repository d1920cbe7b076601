// Rays against the volumes' oriented boxes, and extinction through all volumes.
// Twins: lumivol_core::traversal and march::shadow_transmittance.

// (t_enter, t_exit) in world mm of the ray inside slot v's box; t_enter > t_exit
// when it misses.
fn ray_box(v: u32, origin: vec3f, dir: vec3f) -> vec2f {
    let m = volumes[v].index_from_world;
    let o = (m * vec4f(origin, 1.0)).xyz;
    let d = (m * vec4f(dir, 0.0)).xyz;
    let lo = vec3f(-0.5);
    let hi = volumes[v].dims - 0.5;
    var t0 = -BIG;
    var t1 = BIG;
    for (var a = 0u; a < 3u; a++) {
        if abs(d[a]) < 1e-12 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return vec2f(1.0, 0.0);
            }
            continue;
        }
        let inv = 1.0 / d[a];
        let ta = (lo[a] - o[a]) * inv;
        let tb = (hi[a] - o[a]) * inv;
        t0 = max(t0, min(ta, tb));
        t1 = min(t1, max(ta, tb));
    }
    t0 = max(t0, 0.0);
    if t0 < t1 {
        return vec2f(t0, t1);
    }
    return vec2f(1.0, 0.0);
}

fn union_interval(origin: vec3f, dir: vec3f) -> vec2f {
    var r = vec2f(BIG, -BIG);
    for (var v = 0u; v < scene.volume_count; v++) {
        let i = ray_box(v, origin, dir);
        if i.x < i.y {
            r = vec2f(min(r.x, i.x), max(r.y, i.y));
        }
    }
    return r;
}

fn volume_extinction(v: u32, x: vec3f) -> f32 {
    let p = to_index(v, x);
    if !inside_box(volumes[v].dims, p) || majorant_lookup(v, p) == 0.0 {
        return 0.0;
    }
    return classify(v, sample_s(v, p)).sigma;
}

fn extinction_at(x: vec3f) -> f32 {
    var sigma = 0.0;
    for (var v = 0u; v < scene.volume_count; v++) {
        sigma += volume_extinction(v, x);
    }
    return sigma;
}

fn shadow_transmittance(x: vec3f, to_light: vec3f) -> f32 {
    var t_exit = 0.0;
    for (var v = 0u; v < scene.volume_count; v++) {
        let i = ray_box(v, x, to_light);
        if i.x < i.y {
            t_exit = max(t_exit, i.y);
        }
    }
    if t_exit <= 0.0 {
        return 1.0;
    }
    let n = u32(max(ceil(t_exit / scene.shadow_step_mm), 1.0));
    let dt = t_exit / f32(n);
    let tau_max = -log(max(scene.early_termination, 1e-30));
    var tau = 0.0;
    for (var i = 0u; i < n; i++) {
        tau += extinction_at(x + (f32(i) + 0.5) * dt * to_light) * dt;
        if tau > tau_max {
            return 0.0;
        }
    }
    return exp(-tau);
}
