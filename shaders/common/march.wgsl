// The front-to-back march over all volumes with the Phong, L1 or L2 source term: the
// parts that do not read a particular volume. Twin: lumivol_core::march (and
// march::shadow_transmittance). The kernel file defines `const METHOD: u32`; the
// loops over volumes (union_interval, last_exit, extinction_at, sample_point) are
// generated per volume count by the composer, as is empty_skip.

fn shade_sample(vs: VolumeSample, to_eye: vec3f, t_light: f32) -> vec3f {
    let n = facing_normal(vs.gradient, to_eye);
    let p = phase_split(vs.surfaceness, vs.material.scatter);
    let r = shade_response(n, to_eye, scene.light_dir, p, scene.hg_g, scene.specular, scene.shininess);
    return vs.material.albedo * (scene.irradiance * (t_light * r) + scene.ambient);
}

fn scatter_count(max_samples: u32, surface: f32) -> u32 {
    return min(u32(ceil(f32(max_samples) * (1.0 - surface))), max_samples);
}

// L_k of one scatter sample `sk` at distance r (mm) from the sample `vs`, before its
// weight: albedo · two-point transmittance · HG at the paper's gradient angle.
fn scatter_contribution(vs: VolumeSample, g_hat: vec3f, has_g: bool, sk: VolumeSample, r: f32, g: f32) -> vec3f {
    let gk = length(sk.gradient);
    var c = 0.0;
    if has_g && gk > GRADIENT_EPS {
        c = clamp(1.0 - dot(g_hat, sk.gradient / gk), -1.0, 1.0);
    }
    let atten = exp(-0.5 * (vs.material.sigma + sk.material.sigma) * r);
    return sk.material.albedo * atten * hg_phase(c, g);
}

fn shadow_transmittance(x: vec3f, to_light: vec3f) -> f32 {
    let t_exit = last_exit(x, to_light);
    if t_exit <= 0.0 {
        return 1.0;
    }
    let n = u32(max(ceil(t_exit / scene.shadow_step_mm), 1.0));
    let dt = t_exit / f32(n);
    let tau_max = -log(max(scene.early_termination, 1e-30));
    var tau = 0.0;
    var i = 0u;
    while i < n {
        let s = (f32(i) + 0.5) * dt;
        let xi = x + s * to_light;
        let sigma = extinction_at(xi);
        tau += sigma * dt;
        if tau > tau_max {
            return 0.0;
        }
        if sigma == 0.0 && scene.empty_space_skipping != 0u {
            i = next_sample(i, 0.0, s + empty_skip(xi, to_light), t_exit, 0.5, dt);
        } else {
            i += 1u;
        }
    }
    return exp(-tau);
}

// The light transmittance at x, cast once per point by the first volume with matter.
fn light_at(x: vec3f, ps: ptr<function, PointSample>) -> f32 {
    if (*ps).t_light < 0.0 {
        if METHOD == METHOD_PHONG {
            (*ps).t_light = 1.0;
        } else {
            (*ps).t_light = shadow_transmittance(x, scene.light_dir);
        }
    }
    return (*ps).t_light;
}

struct Accum {
    radiance: vec3f,
    transmittance: f32,
}

fn composite(acc: ptr<function, Accum>, sigma: f32, source: vec3f, step: f32) {
    if sigma <= 0.0 {
        return;
    }
    let alpha = 1.0 - exp(-sigma * step);
    (*acc).radiance += (*acc).transmittance * alpha * source / sigma;
    (*acc).transmittance *= 1.0 - alpha;
}

fn march_ray(origin: vec3f, dir: vec3f, jitter: f32) -> vec4f {
    let span = union_interval(origin, dir);
    if !(span.x < span.y) {
        return vec4f(0.0);
    }
    let step = scene.step_mm;
    let to_eye = -dir;
    var acc = Accum(vec3f(0.0), 1.0);
    var k = 0u;
    loop {
        let t = span.x + (f32(k) + jitter) * step;
        if t > span.y || acc.transmittance < scene.early_termination {
            break;
        }
        let x = origin + t * dir;
        let ps = sample_point(x, to_eye);
        composite(&acc, ps.sigma, ps.source, step);
        // Only an empty sample asks how far the emptiness reaches.
        if ps.sigma == 0.0 && scene.empty_space_skipping != 0u {
            k = next_sample(k, span.x, t + empty_skip(x, dir), span.y, jitter, step);
        } else {
            k += 1u;
        }
    }
    return vec4f(acc.radiance, 1.0 - acc.transmittance);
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
    textureStore(output, id, encode_output(march_ray(scene.cam_origin, dir, jitter)));
}
