// Local shading, no shadows. One thread per pixel.
#import bindings
#import math
#import phase
#import shading
#import march
#import volume
#import loops
#import output

const METHOD: u32 = METHOD_PHONG;

@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) id: vec3u) {
    march_pixel(id.xy);
}
