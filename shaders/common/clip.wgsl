// Clip planes: world half-spaces that keep a clipped volume's matter. Twin:
// lumivol_core::clip.

// How the ray origin + t·dir meets each of the scene's four planes: the t of each
// crossing, whether it enters or leaves the kept side there, and whether it runs
// parallel to a plane on its removed side (then nothing is kept). Unused planes
// (0, 0, 0, 1) are parallel and kept. Twin: lumivol_core::clip::plane_crossings.
struct Crossings {
    t: vec4f,
    enters: vec4<bool>,
    exits: vec4<bool>,
    blocked: bool,
}

fn plane_crossings(origin: vec3f, dir: vec3f) -> Crossings {
    let p = scene.clip_planes;
    let h = vec4f(origin, 1.0);
    let at_origin = vec4f(dot(p[0], h), dot(p[1], h), dot(p[2], h), dot(p[3], h));
    let rate = vec4f(dot(p[0].xyz, dir), dot(p[1].xyz, dir), dot(p[2].xyz, dir), dot(p[3].xyz, dir));
    let flat = abs(rate) < vec4f(1e-12);
    return Crossings(
        -at_origin / select(rate, vec4f(1.0), flat),
        !flat & (rate > vec4f(0.0)),
        !flat & (rate < vec4f(0.0)),
        any(flat & (at_origin < vec4f(0.0))),
    );
}


// Whether this slot's matter at world point x survives the scene's planes. Unrolled
// over the MAX_CLIP_PLANES (4) planes, without a loop (llvmpipe's loops share one
// iteration budget and this runs at every sample); unused planes are (0, 0, 0, 1),
// which keep everything. Twin: lumivol_core::prepared::PreparedVolume::keeps.
fn keeps(slot: u32, x: vec3f) -> bool {
    if volumes[slot].clipped == 0u {
        return true;
    }
    let h = vec4f(x, 1.0);
    let a = min(dot(scene.clip_planes[0], h), dot(scene.clip_planes[1], h));
    let b = min(dot(scene.clip_planes[2], h), dot(scene.clip_planes[3], h));
    return min(a, b) >= 0.0;
}

// The part of the ray interval t (mm along origin + t·dir) on the kept side of this
// slot's planes; empty (t.x >= t.y) when none is. Unused planes (0, 0, 0, 1) are flat
// and keep all. Twin: lumivol_core::clip::clip_interval.
fn clip_interval(slot: u32, origin: vec3f, dir: vec3f, t: vec2f) -> vec2f {
    if volumes[slot].clipped == 0u {
        return t;
    }
    let c = plane_crossings(origin, dir);
    if c.blocked {
        return vec2f(1.0, 0.0);
    }
    let enter = select(vec4f(-BIG), c.t, c.enters);
    let exit = select(vec4f(BIG), c.t, c.exits);
    return vec2f(
        max(t.x, max(max(enter.x, enter.y), max(enter.z, enter.w))),
        min(t.y, min(min(exit.x, exit.y), min(exit.z, exit.w))),
    );
}
