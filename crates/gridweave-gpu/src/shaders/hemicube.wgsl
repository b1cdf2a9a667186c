// The lookup of a hemicube shadow map (shadow.wgsl renders its 5 layers). The shader that
// includes this declares the map array as `maps: texture_depth_2d_array`.

struct Face {
    r: vec4<f32>,
    d: vec4<f32>,
    f: vec4<f32>,
}

// Rows of a side face that lookups reach (the upper half and the centre row).
fn side_rows(res: u32) -> u32 {
    return min(res, res / 2u + 1u);
}

// The CPU ShadowMap::visible rule for a receiver at v from the light (v = p - light), with
// unit normal np, a light facing `normal` whose faces are `faces` in layers layer0.. : false
// behind the light's hemisphere; else the face with the largest depth z, its texel, and
// z <= stored + bias with bias = BIAS_TEXELS * texel footprint * (1 + tan theta) + 1e-6 z
// (tan theta of the receiver's tilt, capped). shadow: bias in texels, largest slope factor,
// near distance, face side in texels.
fn hemicube_visible(v: vec3<f32>, np: vec3<f32>, normal: vec3<f32>, faces: array<Face, 5>, layer0: u32, shadow: vec4<f32>) -> bool {
    if (dot(v, normal) < 0.0) {
        return false;
    }
    var k = 0u;
    var z = dot(v, faces[0].f.xyz);
    for (var q = 1u; q < 5u; q = q + 1u) {
        let zq = dot(v, faces[q].f.xyz);
        if (zq > z) {
            k = q;
            z = zq;
        }
    }
    if (z <= 0.0) {
        return true;
    }
    let res = shadow.w;
    let sx = dot(v, faces[k].r.xyz) / z;
    let sy = dot(v, faces[k].d.xyz) / z;
    let half = 0.5 * res;
    let ires = u32(res);
    var rows = ires;
    if (k > 0u) {
        rows = side_rows(ires);
    }
    let i = min(u32(max(floor(half * (sx + 1.0)), 0.0)), ires - 1u);
    let j = min(u32(max(floor(half * (sy + 1.0)), 0.0)), rows - 1u);
    let d = textureLoad(maps, vec2<u32>(i, j), layer0 + k, 0);
    if (d <= 0.0) {
        return true;
    }
    let stored = shadow.z / d;
    let c = max(abs(dot(np, v)) / length(v), 1e-6);
    let tan_t = min(sqrt(max(1.0 - c * c, 0.0)) / c, shadow.y);
    let texel = z * (2.0 / res) * (1.0 + sx * sx + sy * sy);
    let bias = shadow.x * texel * (1.0 + tan_t) + 1e-6 * z;
    return z <= stored + bias;
}
