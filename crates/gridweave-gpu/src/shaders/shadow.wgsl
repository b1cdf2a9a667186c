// Shadow maps: the scene's depth seen from a light point through one face of its hemicube,
// stored as near / z (z the distance along the face axis): reverse depth, where f32 keeps
// the relative precision of z over the whole range. Cleared to 0: nothing there. Clip
// space (x, y, near, z) puts the near plane at z = near, as the CPU maps clip.

struct ShadowFace {
    // xyz: the light point; w: the near distance
    origin: vec4<f32>,
    // right, down and forward axes of the face: texel (i, j) of a side-`res` face looks
    // along f + sx r + sy d with sx = 2 (i + 0.5) / res - 1, sy = 2 (j + 0.5) / res - 1
    r: vec4<f32>,
    d: vec4<f32>,
    f: vec4<f32>,
}

@group(0) @binding(0) var<uniform> face: ShadowFace;

@vertex
fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> {
    let v = p - face.origin.xyz;
    return vec4<f32>(dot(v, face.r.xyz), -dot(v, face.d.xyz), face.origin.w, dot(v, face.f.xyz));
}
