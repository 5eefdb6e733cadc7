//! Fuzz the whole pipeline on arbitrary bytes: the first byte picks the reader, the rest is
//! the file; a mesh that comes out goes through Topology, Measures under every degenerate-face
//! policy, the operators (d0, d1, ⋆0 of every mass kind, ⋆1, ⋆2, L both ways) and
//! Curvature::compute for every mass kind. Asserts: no panic, and no NaN or infinity in any
//! result that is returned as Ok.
//!
//! Coordinates beyond 1e30 in magnitude (or non-zero below 1e-30) overflow squared norms in
//! the geometry today (issue 13, "Coordinates of about 1e77 and more", worked on elsewhere);
//! such meshes are skipped unless `HODGE_FUZZ_ALL_SCALES=1`, so that the fuzzer looks for
//! other failures.
#![no_main]

#[path = "common.rs"]
mod common;

use hodge::curvature::Curvature;
use hodge::geometry::{DegeneratePolicy, Measures};
use hodge::operators::{self, MassKind, SparseMatrix};
use hodge::topology::Topology;

fn finite_matrix(m: &SparseMatrix, what: &str) {
    if let Some(x) = m.val().iter().find(|x| !x.is_finite()) {
        panic!("{what}: non-finite entry {x}");
    }
}

fn finite(xs: impl IntoIterator<Item = f64>, what: &str) {
    for x in xs {
        assert!(x.is_finite(), "{what}: non-finite value {x}");
    }
}

fn in_scale(p: [f64; 3]) -> bool {
    p.iter()
        .all(|x| *x == 0.0 || (x.abs() < 1e30 && x.abs() > 1e-30))
}

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&pick, bytes)) = data.split_first() else {
        return;
    };
    let format = common::ALL[pick as usize % 4];
    let Some(loaded) = common::read(format, bytes) else {
        return;
    };
    let mesh = &loaded.mesh;
    if std::env::var_os("HODGE_FUZZ_ALL_SCALES").is_none() && !mesh.positions.iter().all(|p| in_scale(p.to_array()))
    {
        return;
    }
    let topo = Topology::new(mesh);
    finite_matrix(&operators::d0(&topo), "d0");
    finite_matrix(&operators::d1(&topo), "d1");
    for policy in [
        DegeneratePolicy::Error,
        DegeneratePolicy::Drop,
        DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP),
    ] {
        let Ok(measures) = Measures::new(mesh, policy) else {
            continue;
        };
        let what = policy.describe();
        finite(measures.double_areas.iter().copied(), &format!("{what}: areas"));
        finite_matrix(&operators::star1(&topo, &measures), &format!("{what}: star1"));
        if let Ok(s2) = operators::star2(&measures) {
            finite_matrix(&s2, &format!("{what}: star2"));
        }
        let l = operators::laplacian(&topo, &measures);
        finite_matrix(&l, &format!("{what}: L"));
        if let Ok(l2) = operators::cotan_laplacian(mesh, policy) {
            assert_eq!(l.col_ptr(), l2.col_ptr(), "{what}: laplacian and cotan_laplacian differ");
            assert_eq!(l.row_idx(), l2.row_idx(), "{what}: laplacian and cotan_laplacian differ");
            assert_eq!(l.val(), l2.val(), "{what}: laplacian and cotan_laplacian differ");
        }
        for kind in MassKind::ALL {
            let w = format!("{what}, {}", kind.name());
            finite_matrix(&operators::star0(mesh, &measures, kind), &format!("{w}: star0"));
            let Ok(c) = Curvature::compute(mesh, &topo, &measures, kind) else {
                continue;
            };
            finite(c.mass.iter().copied(), &format!("{w}: mass"));
            finite(c.mean_curvature.iter().copied(), &format!("{w}: H"));
            finite(c.angle_defect.iter().copied(), &format!("{w}: angle defect"));
            finite(c.gaussian_curvature.iter().copied(), &format!("{w}: K"));
            finite(
                c.principal_curvatures().into_iter().flatten(),
                &format!("{w}: principal curvatures"),
            );
            finite(
                c.normals.iter().flat_map(|n| n.to_array()),
                &format!("{w}: normals"),
            );
            finite(
                c.area_gradient.iter().flat_map(|n| n.to_array()),
                &format!("{w}: area gradient"),
            );
            finite(
                [
                    c.total_mean_curvature,
                    c.total_area,
                    c.gauss_bonnet.total_angle_defect,
                    c.gauss_bonnet.total_geodesic_curvature,
                    c.gauss_bonnet.residual,
                ],
                &format!("{w}: totals"),
            );
        }
    }
});
