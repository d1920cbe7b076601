// Everything that reads one volume slot. The composer instantiates this file once per
// visible volume, replacing SLOT by the slot number, and unrolls the loops over volumes
// (see `loops` in lumivol_render::shader). Why not a loop with a runtime slot index:
// without texture binding arrays the index must pick a texture in a switch, and
// llvmpipe then pays one texture sample per case; specialised code reads exactly one
// texture per fetch (6× faster on the demo scene).
//
// Each function is the twin of the same-named function in lumivol_core (without the
// `_SLOT` suffix): prepared::{to_index, sample_s}, transfer::classify,
// majorant::MajorantGrid::lookup, gradient::{gradient_index, gradient_world},
// traversal::{ray_box, empty_distance, volume_extinction, volume_scattering} and
// sample::{sample_volume, regradient}.

// Trilinear, clamped to the edge; texel centres at integer index coordinates.
fn fetch_SLOT(p: vec3f) -> f32 {
    let uvw = (p + 0.5) / volumes[SLOT].dims;
    return textureSampleLevel(volSLOT, volume_sampler, uvw, 0.0).r;
}

fn to_index_SLOT(x: vec3f) -> vec3f {
    return (volumes[SLOT].index_from_world * vec4f(x, 1.0)).xyz;
}

fn sample_s_SLOT(p: vec3f) -> f32 {
    return clamp(fetch_SLOT(p) * volumes[SLOT].tex_scale + volumes[SLOT].tex_offset, 0.0, 1.0);
}

fn classify_SLOT(s: f32) -> Material {
    let x = clamp(s, 0.0, 1.0) * f32(LUT_SIZE - 1u);
    let i0 = min(u32(floor(x)), LUT_SIZE - 2u);
    let t = x - f32(i0);
    let base = volumes[SLOT].lut_offset + i0;
    let e = mix(lut_albedo_sigma[base], lut_albedo_sigma[base + 1u], t);
    let beta = mix(lut_scatter[base], lut_scatter[base + 1u], t);
    return Material(e.rgb, e.a * volumes[SLOT].density, beta);
}

fn majorant_lookup_SLOT(p: vec3f) -> f32 {
    let nb = volumes[SLOT].bricks;
    let b = vec3u(clamp(vec3i(floor(p / BRICK)), vec3i(0), vec3i(nb) - 1));
    return majorants[volumes[SLOT].majorant_offset + b.x + nb.x * (b.y + nb.y * b.z)];
}

fn gradient_index_SLOT(p: vec3f) -> vec3f {
    let dx = sample_s_SLOT(p + vec3f(1.0, 0.0, 0.0)) - sample_s_SLOT(p - vec3f(1.0, 0.0, 0.0));
    let dy = sample_s_SLOT(p + vec3f(0.0, 1.0, 0.0)) - sample_s_SLOT(p - vec3f(0.0, 1.0, 0.0));
    let dz = sample_s_SLOT(p + vec3f(0.0, 0.0, 1.0)) - sample_s_SLOT(p - vec3f(0.0, 0.0, 1.0));
    return 0.5 * vec3f(dx, dy, dz);
}

fn gradient_world_SLOT(p: vec3f) -> vec3f {
    return volumes[SLOT].gradient_to_world * gradient_index_SLOT(p);
}

fn ray_box_SLOT(origin: vec3f, dir: vec3f) -> vec2f {
    return ray_box_index(volumes[SLOT].index_from_world, volumes[SLOT].dims, origin, dir);
}

fn empty_distance_SLOT(x: vec3f, dir: vec3f) -> f32 {
    let p = to_index_SLOT(x);
    if !inside_box(volumes[SLOT].dims, p) {
        let i = ray_box_SLOT(x, dir);
        return select(BIG, i.x, i.x < i.y);
    }
    if majorant_lookup_SLOT(p) > 0.0 {
        return 0.0;
    }
    let d = (volumes[SLOT].index_from_world * vec4f(dir, 0.0)).xyz;
    return brick_exit(volumes[SLOT].dims, volumes[SLOT].bricks, p, d);
}

fn volume_extinction_SLOT(x: vec3f) -> f32 {
    let p = to_index_SLOT(x);
    if !inside_box(volumes[SLOT].dims, p) || majorant_lookup_SLOT(p) == 0.0 {
        return 0.0;
    }
    return classify_SLOT(sample_s_SLOT(p)).sigma;
}

// (extinction × albedo, extinction), per mm.
fn volume_scattering_SLOT(x: vec3f) -> vec4f {
    let p = to_index_SLOT(x);
    if !inside_box(volumes[SLOT].dims, p) || majorant_lookup_SLOT(p) == 0.0 {
        return vec4f(0.0);
    }
    let m = classify_SLOT(sample_s_SLOT(p));
    return vec4f(m.albedo * m.sigma, m.sigma);
}

fn sample_volume_SLOT(x: vec3f) -> VolumeSample {
    var vs: VolumeSample;
    vs.valid = false;
    let p = to_index_SLOT(x);
    if !inside_box(volumes[SLOT].dims, p) || majorant_lookup_SLOT(p) == 0.0 {
        return vs;
    }
    vs.material = classify_SLOT(sample_s_SLOT(p));
    if vs.material.sigma <= 0.0 {
        return vs;
    }
    vs.valid = true;
    regradient_SLOT(x, &vs);
    return vs;
}

// Twin: lumivol_core::sample::regradient.
fn regradient_SLOT(x: vec3f, vs: ptr<function, VolumeSample>) {
    (*vs).gradient = gradient_world_SLOT(to_index_SLOT(x));
    (*vs).surfaceness = surfaceness(length((*vs).gradient), scene.surface_gradient);
}
