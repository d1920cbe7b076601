// The front-to-back march over all volumes with the Phong, L1 or L2 source term.
// Twin: lumivol_core::march. The including kernel defines `const METHOD: u32`.

struct VolumeSample {
    material: Material,
    gradient: vec3f,
    surfaceness: f32,
    valid: bool,
}

fn sample_volume(v: u32, x: vec3f) -> VolumeSample {
    var vs: VolumeSample;
    vs.valid = false;
    let p = to_index(v, x);
    if !inside_box(volumes[v].dims, p) || majorant_lookup(v, p) == 0.0 {
        return vs;
    }
    vs.material = classify(v, sample_s(v, p));
    if vs.material.sigma <= 0.0 {
        return vs;
    }
    vs.gradient = gradient_world(v, p);
    vs.surfaceness = surfaceness(length(vs.gradient), scene.surface_gradient);
    vs.valid = true;
    return vs;
}

fn shade_sample(vs: VolumeSample, to_eye: vec3f, t_light: f32) -> vec3f {
    let n = facing_normal(vs.gradient, to_eye);
    let p = phase_split(vs.surfaceness, vs.material.scatter);
    let r = shade_response(n, to_eye, scene.light_dir, p, scene.hg_g, scene.specular, scene.shininess);
    return vs.material.albedo * (scene.irradiance * (t_light * r) + scene.ambient);
}

fn scatter_count(max_samples: u32, surface: f32) -> u32 {
    return min(u32(ceil(f32(max_samples) * (1.0 - surface))), max_samples);
}

fn scatter_l2(v: u32, x: vec3f, vs: VolumeSample) -> vec3f {
    let n = scatter_count(scene.max_scatter_samples, vs.surfaceness);
    if n == 0u {
        return vec3f(0.0);
    }
    let g_len = length(vs.gradient);
    let has_g = g_len > GRADIENT_EPS;
    let g_hat = select(vec3f(0.0), vs.gradient / g_len, has_g);
    let axis = select(scene.light_dir, -g_hat, has_g);
    let tb = orthonormal_basis(axis);
    var sum = vec3f(0.0);
    var weight = 0.0;
    for (var k = 0u; k < n; k++) {
        let sp = scene.pattern[k];
        let o = sp.xyz * scene.scatter_radius_mm;
        let xk = x + o.x * tb[0] + o.y * tb[1] + o.z * axis;
        let r = length(o);
        let sk = sample_volume(v, xk);
        if sk.valid {
            let w = sp.w * (0.25 + sk.surfaceness);
            let gk = length(sk.gradient);
            var c = 0.0;
            if has_g && gk > GRADIENT_EPS {
                c = clamp(1.0 - dot(g_hat, sk.gradient / gk), -1.0, 1.0);
            }
            let atten = exp(-0.5 * (vs.material.sigma + sk.material.sigma) * r);
            sum += w * sk.material.albedo * atten * hg_phase(c, scene.hg_g);
            weight += w;
        } else {
            weight += 0.25 * sp.w;
        }
    }
    return sum / weight;
}

// (total extinction, extinction-weighted source) at world point x.
fn sample_point(x: vec3f, to_eye: vec3f) -> vec4f {
    var sigma = 0.0;
    var source = vec3f(0.0);
    var t_light = -1.0;
    for (var v = 0u; v < scene.volume_count; v++) {
        let vs = sample_volume(v, x);
        if !vs.valid {
            continue;
        }
        if t_light < 0.0 {
            if METHOD == METHOD_PHONG {
                t_light = 1.0;
            } else {
                t_light = shadow_transmittance(x, scene.light_dir);
            }
        }
        var s = shade_sample(vs, to_eye, t_light);
        if METHOD == METHOD_L2 && vs.material.scatter > 0.0 && t_light > 0.0 {
            let extra = scatter_l2(v, x, vs);
            s += vs.material.albedo * vs.material.scatter * scene.irradiance * t_light * extra;
        }
        sigma += vs.material.sigma;
        source += vs.material.sigma * s;
    }
    return vec4f(source, sigma);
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
        k += 1u;
        let ss = sample_point(origin + t * dir, to_eye);
        composite(&acc, ss.w, ss.xyz, step);
    }
    return vec4f(acc.radiance, 1.0 - acc.transmittance);
}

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
