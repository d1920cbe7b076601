// The BRDF/phase split shared by every method. Twin: lumivol_core::shading.

fn facing_normal(gradient: vec3f, to_eye: vec3f) -> vec3f {
    let len = length(gradient);
    if len < 1e-12 {
        return vec3f(0.0);
    }
    let n = -gradient / len;
    return select(n, -n, dot(n, to_eye) < 0.0);
}

fn phase_split(surface: f32, scatter: f32) -> f32 {
    return surface * (1.0 - scatter);
}

fn brdf_cos(n: vec3f, to_eye: vec3f, to_light: vec3f, specular: f32, shininess: f32) -> f32 {
    let nl = dot(n, to_light);
    if nl <= 0.0 {
        return 0.0;
    }
    let hv = to_eye + to_light;
    let hl = length(hv);
    let h = select(vec3f(0.0), hv / hl, hl > 0.0);
    let nh = max(dot(n, h), 0.0);
    return nl * ((1.0 - specular) / PI + specular * (shininess + 8.0) / (8.0 * PI) * pow(nh, shininess));
}

fn shade_response(n: vec3f, to_eye: vec3f, to_light: vec3f, p_surface: f32, g: f32, specular: f32, shininess: f32) -> f32 {
    var surface = 0.0;
    if p_surface > 0.0 {
        surface = brdf_cos(n, to_eye, to_light, specular, shininess);
    }
    return p_surface * surface + (1.0 - p_surface) * hg_phase(-dot(to_light, to_eye), g);
}
