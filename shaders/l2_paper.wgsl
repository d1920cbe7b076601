// The paper's L2: L1 plus the gradient-guided scatter samples.
// Twin: lumivol_core::l2_paper.
#import common

fn light_sample(x: vec3f, sigma: f32) -> LightSample {
    return shadowed_light(x, sigma, TAU_OPAQUE);
}

fn scatter_count(max_samples: u32, surface: f32) -> u32 {
    return min(u32(ceil(f32(max_samples) * (1.0 - surface))), max_samples);
}

// L_k of one scatter sample sk at distance r (mm) from the sample vs, before its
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

fn scatter_l2(slot: u32, x: vec3f, vs: VolumeSample, n: u32) -> vec3f {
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
    var k = 0u;
    loop {
        let sp = scene.pattern[k];
        let o = sp.xyz * scene.scatter_radius_mm;
        let sk = sample_volume(slot, x + o.x * tb[0] + o.y * tb[1] + o.z * axis);
        if sk.valid {
            let w = sp.w * (0.25 + sk.surfaceness);
            sum += w * scatter_contribution(vs, g_hat, has_g, sk, length(o), scene.hg_g);
            weight += w;
        } else {
            weight += 0.25 * sp.w;
        }
        k += 1u;
        if k >= n {
            break;
        }
    }
    return sum / weight;
}

fn source(slot: u32, x: vec3f, vs: VolumeSample, to_eye: vec3f, light: LightSample) -> Source {
    var s = shade_sample(vs, to_eye, light);
    // The count folds in the beta = 0 and unlit cases, so that no lane enters the scatter
    // loop without work (llvmpipe runs a masked-off branch's loop otherwise).
    let lit = vs.material.scatter > 0.0 && light.transmittance > 0.0;
    let n = select(0u, scatter_count(scene.max_scatter_samples, vs.surfaceness), lit);
    s.light += vs.material.albedo * vs.material.scatter * scene.irradiance * light.transmittance * scatter_l2(slot, x, vs, n);
    return s;
}
