// The lookup of a hemicube shadow map (shadow.wgsl renders its 5 faces). Face F is tile
// F mod tiles^2 of layer F / tiles^2, tiles x tiles tiles a layer. The shader that includes
// this declares the map array as `maps: texture_depth_2d_array`.

// Rows of a side face that lookups reach (the upper half and the centre row).
fn side_rows(res: u32) -> u32 {
    return min(res, res / 2u + 1u);
}

// The CPU ShadowMap::visible rule for a receiver at v from the light (v = p - light) with
// unit normal np, a light facing unit n with tangents t1, t2 = n x t1 (the frame of the Rust
// `hemicube`: face 0 along n with right t1 and down t2, faces 1-4 along t1, -t1, t2, -t2 with
// down -n and right down x forward), stored as faces face0..: false behind the light's
// hemisphere; else the face with the largest depth z (the first on a tie), its texel, and
// z <= stored + bias with bias = BIAS_TEXELS * texel footprint * (1 + tan theta) + 1e-6 z
// (tan theta of the receiver's tilt, capped). shadow: bias in texels, largest slope factor,
// near distance, face side in texels.
fn hemicube_visible(v: vec3<f32>, np: vec3<f32>, n: vec3<f32>, t1: vec3<f32>, t2: vec3<f32>, face0: u32, shadow: vec4<f32>, tiles: u32) -> bool {
    let a = dot(v, n);
    if (a < 0.0) {
        return false;
    }
    let b = dot(v, t1);
    let c = dot(v, t2);
    // (depth, right, down) along each face: r . v and d . v from the frame
    var k = 0u;
    var z = a;
    var rx = b;
    var dy = c;
    if (b > z) {
        k = 1u;
        z = b;
        rx = -c;
        dy = -a;
    }
    if (-b > z) {
        k = 2u;
        z = -b;
        rx = c;
        dy = -a;
    }
    if (c > z) {
        k = 3u;
        z = c;
        rx = b;
        dy = -a;
    }
    if (-c > z) {
        k = 4u;
        z = -c;
        rx = -b;
        dy = -a;
    }
    if (z <= 0.0) {
        return true;
    }
    let res = shadow.w;
    let sx = rx / z;
    let sy = dy / z;
    let half = 0.5 * res;
    let ires = u32(res);
    var rows = ires;
    if (k > 0u) {
        rows = side_rows(ires);
    }
    let i = min(u32(max(floor(half * (sx + 1.0)), 0.0)), ires - 1u);
    let j = min(u32(max(floor(half * (sy + 1.0)), 0.0)), rows - 1u);
    let face = face0 + k;
    let per_layer = tiles * tiles;
    let t = face % per_layer;
    let d = textureLoad(maps, vec2<u32>((t % tiles) * ires + i, (t / tiles) * ires + j), face / per_layer, 0);
    if (d <= 0.0) {
        return true;
    }
    let stored = shadow.z / d;
    let cos_t = max(abs(dot(np, v)) / length(v), 1e-6);
    let tan_t = min(sqrt(max(1.0 - cos_t * cos_t, 0.0)) / cos_t, shadow.y);
    let texel = z * (2.0 / res) * (1.0 + sx * sx + sy * sy);
    let bias = shadow.x * texel * (1.0 + tan_t) + 1e-6 * z;
    return z <= stored + bias;
}
