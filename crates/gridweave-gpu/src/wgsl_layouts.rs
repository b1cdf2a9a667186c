//! The structs the shaders share with Rust are written twice (WGSL has no way to take Rust's
//! definitions): this test reads each WGSL struct with naga, the WGSL front end wgpu uses,
//! and checks that its size and every member's offset are those of the `#[repr(C)]` Rust
//! struct uploaded into it.
use std::mem::{offset_of, size_of};

/// (member name, offset) of every member of the WGSL struct `name`, and its size.
fn wgsl_struct(source: &str, name: &str) -> (Vec<(String, u32)>, u32) {
    let module = naga::front::wgsl::parse_str(source).expect("the shader parses");
    let ty = module
        .types
        .iter()
        .map(|(_, t)| t)
        .find(|t| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name} in the shader"));
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
            *span,
        ),
        other => panic!("{name} is not a struct: {other:?}"),
    }
}

fn check(source: &str, name: &str, size: usize, want: &[(&str, usize)]) {
    let (members, span) = wgsl_struct(source, name);
    assert_eq!(span as usize, size, "size of {name}");
    let want: Vec<(String, u32)> = want
        .iter()
        .map(|(n, o)| (n.to_string(), *o as u32))
        .collect();
    assert_eq!(members, want, "members of {name}");
}

#[test]
fn interleave_params_agree() {
    use crate::interleave::Params as P;
    check(
        include_str!("shaders/interleave.wgsl"),
        "Params",
        size_of::<P>(),
        &[
            ("width", offset_of!(P, width)),
            ("height", offset_of!(P, height)),
            ("layers", offset_of!(P, layers)),
            ("weighted", offset_of!(P, weighted)),
            ("words", offset_of!(P, words)),
            ("xbits", offset_of!(P, xbits)),
            ("ybits", offset_of!(P, ybits)),
            ("pad", offset_of!(P, pad)),
        ],
    );
}

#[test]
fn triangle_grid_view_agrees() {
    use crate::triangles::GridView as G;
    check(
        crate::triangles::TRIANGLES_WGSL,
        "GridView",
        size_of::<G>(),
        &[
            ("offset", offset_of!(G, offset)),
            ("spacing", offset_of!(G, spacing)),
            ("size", offset_of!(G, size)),
            ("zrange", offset_of!(G, zrange)),
            ("zbias", offset_of!(G, zbias)),
            ("pad", offset_of!(G, pad)),
        ],
    );
}

#[test]
fn volume_structs_agree() {
    use crate::volume::{GridRay as R, Params as P};
    let src = include_str!("shaders/volume.wgsl");
    check(
        src,
        "Params",
        size_of::<P>(),
        &[
            ("dims", offset_of!(P, dims)),
            ("dir", offset_of!(P, dir)),
            ("near", offset_of!(P, near)),
            ("delta", offset_of!(P, delta)),
            ("planes", offset_of!(P, planes)),
            ("bits8", offset_of!(P, bits8)),
            ("stop", offset_of!(P, stop)),
            ("lut_max", offset_of!(P, lut_max)),
            ("low", offset_of!(P, low)),
            ("scale", offset_of!(P, scale)),
        ],
    );
    check(
        src,
        "GridRay",
        size_of::<R>(),
        &[
            ("origin", offset_of!(R, origin)),
            ("da", offset_of!(R, da)),
            ("db", offset_of!(R, db)),
            ("size", offset_of!(R, size)),
        ],
    );
}

#[test]
fn lit_structs_agree() {
    use crate::lit::{LitGrid as G, LitParams as P, Tri as T};
    use crate::shadow::ShadowFace as S;
    use crate::triangles::GridView;
    check(
        include_str!("shaders/shadow.wgsl"),
        "ShadowFace",
        size_of::<S>(),
        &[
            ("origin", offset_of!(S, origin)),
            ("r", offset_of!(S, r)),
            ("d", offset_of!(S, d)),
            ("f", offset_of!(S, f)),
        ],
    );
    let src = crate::lit::LIT_WGSL;
    check(
        src,
        "LitGrid",
        size_of::<G>(),
        &[
            ("view", offset_of!(G, view)),
            ("light", offset_of!(G, light)),
            ("layer", offset_of!(G, layer)),
        ],
    );
    assert_eq!(
        wgsl_struct(src, "GridView").1 as usize,
        size_of::<GridView>()
    );
    check(
        src,
        "LitParams",
        size_of::<P>(),
        &[
            ("eye", offset_of!(P, eye)),
            ("d0", offset_of!(P, d0)),
            ("dx", offset_of!(P, dx)),
            ("dy", offset_of!(P, dy)),
            ("light_n", offset_of!(P, light_n)),
            ("radiance", offset_of!(P, radiance)),
            ("shadow", offset_of!(P, shadow)),
            ("tiles", offset_of!(P, tiles)),
            ("t1", offset_of!(P, t1)),
            ("t2", offset_of!(P, t2)),
        ],
    );
    check(
        src,
        "Tri",
        size_of::<T>(),
        &[
            ("v0", offset_of!(T, v0)),
            ("n", offset_of!(T, n)),
            ("color", offset_of!(T, color)),
        ],
    );
}

#[test]
fn radiosity_structs_agree() {
    use crate::radiosity::{GpuVpl as V, Pixel as X, RadParams as P};
    let src = crate::radiosity::RADIOSITY_WGSL;
    check(
        src,
        "RadParams",
        size_of::<P>(),
        &[
            ("width", offset_of!(P, width)),
            ("height", offset_of!(P, height)),
            ("subsets", offset_of!(P, subsets)),
            ("tiles", offset_of!(P, tiles)),
            ("shadow", offset_of!(P, shadow)),
            ("floor2", offset_of!(P, floor2)),
        ],
    );
    check(
        src,
        "Pixel",
        size_of::<X>(),
        &[("p", offset_of!(X, p)), ("n", offset_of!(X, n))],
    );
    check(
        src,
        "GpuVpl",
        size_of::<V>(),
        &[
            ("pos", offset_of!(V, pos)),
            ("n", offset_of!(V, n)),
            ("flux", offset_of!(V, flux)),
            ("t1", offset_of!(V, t1)),
            ("t2", offset_of!(V, t2)),
        ],
    );
}
