//! What can be exported: the [`Quantity`] names and, for each, the facts recorded with its file
//! ([`QuantityInfo`]), as one table of named fields.

use crate::error::{Error, Result};
use crate::intrinsic::LaplacianKind;
use crate::operators::MassKind;
use std::str::FromStr;

/// Everything [`export`](super::export()) can write.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quantity {
    /// The cotan Laplacian L (V×V, symmetric positive semidefinite, weak).
    L,
    /// The diagonal mass matrix of the chosen [`MassKind`](crate::operators::MassKind) (V×V).
    M,
    /// The linear-FEM (Galerkin) mass matrix (V×V).
    MGalerkin,
    /// d0 (E×V).
    D0,
    /// d1 (F×E).
    D1,
    /// ⋆0 (V×V diagonal, the chosen mass kind; equal to M).
    Star0,
    /// ⋆1 (E×E diagonal, cotan weights).
    Star1,
    /// ⋆2 (F×F diagonal, 1/A_f).
    Star2,
    /// ⋆0⁻¹ (0 at unreferenced vertices; not defined if a referenced vertex has zero mass).
    Star0Inv,
    /// ⋆1⁻¹ (not defined if a cotan weight is zero: an error when asked for by name, skipped
    /// by `all`).
    Star1Inv,
    /// ⋆2⁻¹ (diagonal A_f).
    Star2Inv,
    /// Vertex positions (V×3).
    V,
    /// Triangles (F×3, 0-based vertex indices).
    F,
    /// Edges (E×2, 0-based, tail < head; the row order of d0).
    E,
    /// Pointwise signed mean curvature (V).
    H,
    /// Pointwise Gaussian curvature (V).
    K,
    /// Pointwise mean-curvature normal (V×3).
    HN,
    /// Unit vertex normals (V×3).
    Normals,
    /// Vertex dual areas, the mass diagonal (V).
    Area,
    /// Integrated angle defects (V).
    AngleDefect,
    /// The gradient G (3F×V, pointwise; rows `3f..3f+2` the x, y, z on face `f`).
    G,
    /// The weak divergence D = −GᵀA (V×3F).
    D,
    /// Per-face areas (F).
    FaceArea,
    /// Per-face unit normals (F×3).
    FaceNormal,
    /// The weak Hodge Laplacian on 1-forms (E×E, symmetric; the chosen mass kind for ⋆0).
    Delta1,
    /// The weak Hodge Laplacian on 2-forms (F×F, symmetric; not defined if a cotan weight is
    /// zero: an error when asked for by name, skipped by `all`).
    Delta2,
    /// The Laplacian of the intrinsic Delaunay triangulation (V×V; not in `all`).
    LIdt,
    /// The barycentric mass of the intrinsic Delaunay triangulation (V×V diagonal; not in `all`;
    /// `M` under [`LaplacianKind::IntrinsicDelaunay`] is its mass of the export's kind).
    MIdt,
    /// The robust (tufted, mollified) Laplacian of Sharp and Crane 2020 (V×V; not in `all`).
    LRobust,
    /// The barycentric mass of the robust Laplacian (V×V diagonal; not in `all`; `M` under
    /// [`LaplacianKind::Robust`] is its mass of the export's kind).
    MRobust,
}

/// What a [`Quantity`] is, as recorded in the files and the manifest.
#[derive(Debug, Clone, Copy)]
pub struct QuantityInfo {
    /// Name on the command line and the file stem.
    pub name: &'static str,
    /// What it is, with its formula (ASCII, so that every Matrix Market reader accepts it).
    pub description: &'static str,
    /// What the rows index.
    pub rows: &'static str,
    /// What the columns index.
    pub columns: &'static str,
    /// Sign convention or normalisation.
    pub convention: &'static str,
    /// `weak (integrated)`, `pointwise` or `topological`.
    pub integration: &'static str,
    /// Whether it depends on the chosen mass kind.
    pub uses_mass: bool,
    /// Whether it is a sparse operator (else a dense array).
    pub sparse: bool,
    /// Whether a sparse operator is symmetric (written as Matrix Market `symmetric`).
    pub symmetric: bool,
}

impl Quantity {
    /// Every quantity, in the order `--ops all` writes them (those defined on the mesh; see
    /// [`Request`]).
    pub const ALL: [Quantity; 26] = [
        Quantity::L,
        Quantity::M,
        Quantity::MGalerkin,
        Quantity::D0,
        Quantity::D1,
        Quantity::Star0,
        Quantity::Star1,
        Quantity::Star2,
        Quantity::Star0Inv,
        Quantity::Star1Inv,
        Quantity::Star2Inv,
        Quantity::V,
        Quantity::F,
        Quantity::E,
        Quantity::H,
        Quantity::K,
        Quantity::HN,
        Quantity::Normals,
        Quantity::Area,
        Quantity::AngleDefect,
        Quantity::G,
        Quantity::D,
        Quantity::FaceArea,
        Quantity::FaceNormal,
        Quantity::Delta1,
        Quantity::Delta2,
    ];

    /// The intrinsic operators ([`crate::intrinsic`]): exported when named, not by `all`
    /// (they cost edge flips, and `all` is the cotan set).
    pub const INTRINSIC: [Quantity; 4] = [
        Quantity::LIdt,
        Quantity::MIdt,
        Quantity::LRobust,
        Quantity::MRobust,
    ];

    /// The facts recorded with it.
    pub fn info(&self) -> QuantityInfo {
        const PSD: &str = "positive semidefinite; L_ij = -(cot a + cot b)/2 off the diagonal, L_ii = sum_j w_ij, L 1 = 0; libigl's cotmatrix = -L";
        match self {
            Quantity::L => QuantityInfo {
                name: "L",
                description: "cotan Laplacian L = d0^T *1 d0",
                rows: "vertices",
                columns: "vertices",
                convention: PSD,
                integration: "weak (integrated); the pointwise Laplace-Beltrami operator is M^-1 L",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::M => QuantityInfo {
                name: "M",
                description: "diagonal (lumped) mass matrix: vertex dual areas A_i",
                rows: "vertices",
                columns: "vertices",
                convention: "positive diagonal (circumcentric may be negative); u^T M v integrates u v",
                integration: "weak (integrated)",
                uses_mass: true,
                sparse: true,
                symmetric: true,
            },
            Quantity::MGalerkin => QuantityInfo {
                name: "M_galerkin",
                description: "linear-FEM (Galerkin) mass matrix: M_ij = sum A_f/12 over faces with edge ij, M_ii = sum A_f/6",
                rows: "vertices",
                columns: "vertices",
                convention: "symmetric positive definite on referenced vertices; row sums are the barycentric areas",
                integration: "weak (integrated)",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::D0 => QuantityInfo {
                name: "d0",
                description: "exterior derivative on 0-forms",
                rows: "edges (oriented lower -> higher vertex index)",
                columns: "vertices",
                convention: "-1 at the edge's tail (lower index), +1 at its head",
                integration: "topological (metric-free)",
                uses_mass: false,
                sparse: true,
                symmetric: false,
            },
            Quantity::D1 => QuantityInfo {
                name: "d1",
                description: "exterior derivative on 1-forms",
                rows: "faces",
                columns: "edges (oriented lower -> higher vertex index)",
                convention: "+1 where the face traverses the edge tail -> head, -1 otherwise; d1 d0 = 0",
                integration: "topological (metric-free)",
                uses_mass: false,
                sparse: true,
                symmetric: false,
            },
            Quantity::Star0 => QuantityInfo {
                name: "star0",
                description: "Hodge star on 0-forms: vertex dual areas A_i (the chosen mass kind; equals M)",
                rows: "vertices",
                columns: "vertices",
                convention: "diagonal",
                integration: "maps pointwise 0-form values to integrated dual 2-forms",
                uses_mass: true,
                sparse: true,
                symmetric: true,
            },
            Quantity::Star1 => QuantityInfo {
                name: "star1",
                description: "Hodge star on 1-forms: cotan weights w_e = (cot a + cot b)/2 (one cotangent on a boundary edge)",
                rows: "edges",
                columns: "edges",
                convention: "diagonal; may be zero or negative on meshes with obtuse angles",
                integration: "dual/primal length ratio",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::Star2 => QuantityInfo {
                name: "star2",
                description: "Hodge star on 2-forms: 1/A_f",
                rows: "faces",
                columns: "faces",
                convention: "diagonal, positive",
                integration: "maps integrated 2-forms to pointwise values",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::Star0Inv => QuantityInfo {
                name: "star0_inv",
                description: "inverse Hodge star on 0-forms: 1/A_i",
                rows: "vertices",
                columns: "vertices",
                convention: "diagonal; 0 at unreferenced vertices (pseudo-inverse)",
                integration: "maps integrated dual 2-forms to pointwise values",
                uses_mass: true,
                sparse: true,
                symmetric: true,
            },
            Quantity::Star1Inv => QuantityInfo {
                name: "star1_inv",
                description: "inverse Hodge star on 1-forms: 1/w_e",
                rows: "edges",
                columns: "edges",
                convention: "diagonal",
                integration: "primal/dual length ratio",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::Star2Inv => QuantityInfo {
                name: "star2_inv",
                description: "inverse Hodge star on 2-forms: A_f",
                rows: "faces",
                columns: "faces",
                convention: "diagonal, positive",
                integration: "maps pointwise values to integrated 2-forms",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::V => QuantityInfo {
                name: "V",
                description: "vertex positions",
                rows: "vertices",
                columns: "x, y, z",
                convention: "as read from the mesh",
                integration: "pointwise",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::F => QuantityInfo {
                name: "F",
                description: "triangles (polygons fan-split from their first corner)",
                rows: "faces",
                columns: "corners 0, 1, 2 (0-based vertex indices)",
                convention: "0-based; the orientation of each face as given",
                integration: "topological",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::E => QuantityInfo {
                name: "E",
                description: "edges, the row order of d0 and the column order of d1",
                rows: "edges",
                columns: "tail, head (0-based vertex indices)",
                convention: "tail < head",
                integration: "topological",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::H => QuantityInfo {
                name: "H",
                description: "signed mean curvature H_i = +-|H_i N_i|, the sign of H_i N_i . n_i",
                rows: "vertices",
                columns: "value",
                convention: "H > 0 on a sphere with outward normals",
                integration: "pointwise",
                uses_mass: true,
                sparse: false,
                symmetric: false,
            },
            Quantity::K => QuantityInfo {
                name: "K",
                description: "Gaussian curvature K_i = D_i / A_i (angle defect over dual area); boundary vertices as documented by hodge::curvature::Curvature",
                rows: "vertices",
                columns: "value",
                convention: "K > 0 on a sphere",
                integration: "pointwise",
                uses_mass: true,
                sparse: false,
                symmetric: false,
            },
            Quantity::HN => QuantityInfo {
                name: "HN",
                description: "mean-curvature normal H_i N_i = (M^-1 L x)_i / 2",
                rows: "vertices",
                columns: "x, y, z",
                convention: "H N with N the outward normal: points outward on a sphere (2HN = M^-1 L x)",
                integration: "pointwise",
                uses_mass: true,
                sparse: false,
                symmetric: false,
            },
            Quantity::Normals => QuantityInfo {
                name: "normals",
                description: "unit vertex normals (area weighted)",
                rows: "vertices",
                columns: "x, y, z",
                convention: "outward for a consistently oriented closed mesh",
                integration: "pointwise",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::Area => QuantityInfo {
                name: "area",
                description: "vertex dual areas A_i (the mass diagonal)",
                rows: "vertices",
                columns: "value",
                convention: "0 at unreferenced vertices",
                integration: "weak (integrated): the area of the dual cell",
                uses_mass: true,
                sparse: false,
                symmetric: false,
            },
            Quantity::AngleDefect => QuantityInfo {
                name: "angle_defect",
                description: "angle defect D_i = 2 pi - sum of corner angles (interior), pi - sum (boundary: integrated geodesic curvature)",
                rows: "vertices",
                columns: "value",
                convention: "sum_i D_i = 2 pi chi; equals igl.gaussian_curvature at interior vertices",
                integration: "weak (integrated)",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::G => QuantityInfo {
                name: "G",
                description: "gradient of piecewise-linear vertex functions: (G u)_{3f+c} = component c of grad u on face f, grad phi_k = n_f x e_k / (2 A_f)",
                rows: "3F: rows 3f, 3f+1, 3f+2 are the x, y, z components on face f",
                columns: "vertices",
                convention: "G 1 = 0; G^T A G = L with A the face areas (each repeated 3 times); 0 rows on degenerate faces",
                integration: "pointwise (per-face vectors)",
                uses_mass: false,
                sparse: true,
                symmetric: false,
            },
            Quantity::D => QuantityInfo {
                name: "D",
                description: "weak divergence of per-face vector fields D = -G^T A: (D X)_i = -sum_f A_f grad phi_i . X_f",
                rows: "vertices",
                columns: "3F: columns 3f, 3f+1, 3f+2 are the x, y, z components on face f",
                convention: "D G = -L (L positive semidefinite): div grad is the weak Laplacian; no boundary term",
                integration: "weak (integrated against the hat functions)",
                uses_mass: false,
                sparse: true,
                symmetric: false,
            },
            Quantity::FaceArea => QuantityInfo {
                name: "face_area",
                description: "face areas A_f",
                rows: "faces",
                columns: "value",
                convention: "0 on degenerate faces; the diagonal A of G^T A G = L (repeated 3 times)",
                integration: "weak (integrated): the area of the face",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::FaceNormal => QuantityInfo {
                name: "face_normal",
                description: "unit face normals (p1 - p0) x (p2 - p0), normalised",
                rows: "faces",
                columns: "x, y, z",
                convention: "right-hand rule on each face's corner order; 0 on degenerate faces",
                integration: "pointwise",
                uses_mass: false,
                sparse: false,
                symmetric: false,
            },
            Quantity::Delta1 => QuantityInfo {
                name: "Delta1",
                description: "Hodge Laplacian on 1-forms: *1 d0 *0^-1 d0^T *1 + d1^T *2 d1 (*0 the chosen mass kind)",
                rows: "edges (oriented lower -> higher vertex index)",
                columns: "edges",
                convention: "positive semidefinite where every cotan weight (*1) and mass is positive; indefinite where *1 has negative entries (obtuse triangles: use a Delaunay mesh); null space the harmonic 1-forms (2g)",
                integration: "weak (integrated): maps primal 1-forms to dual 1-forms; pointwise is *1^-1 Delta1",
                uses_mass: true,
                sparse: true,
                symmetric: true,
            },
            Quantity::Delta2 => QuantityInfo {
                name: "Delta2",
                description: "Hodge Laplacian on 2-forms: *2 d1 *1^-1 d1^T *2",
                rows: "faces",
                columns: "faces",
                convention: "positive semidefinite where every cotan weight (*1) is positive, indefinite otherwise; constants per closed component in the null space",
                integration: "weak (integrated): maps integrated 2-forms to dual 0-forms; pointwise is *2^-1 Delta2",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::LIdt => QuantityInfo {
                name: "L_idt",
                description: "Laplacian of the intrinsic Delaunay triangulation (edge flips on lengths; boundary and non-manifold edges kept)",
                rows: "vertices",
                columns: "vertices",
                convention: PSD,
                integration: "weak (integrated); the pointwise operator is M_idt^-1 L_idt",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::MIdt => QuantityInfo {
                name: "M_idt",
                description: "barycentric mass of the intrinsic Delaunay triangulation: A_f/3 per corner",
                rows: "vertices",
                columns: "vertices",
                convention: "nonnegative diagonal, sums to the area",
                integration: "weak (integrated)",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::LRobust => QuantityInfo {
                name: "L_robust",
                description: "robust Laplacian (Sharp and Crane 2020): tufted cover, mollification factor 1e-5, intrinsic Delaunay, half the cover's L; robust_laplacian.mesh_laplacian",
                rows: "vertices",
                columns: "vertices",
                convention: PSD,
                integration: "weak (integrated); the pointwise operator is M_robust^-1 L_robust",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
            Quantity::MRobust => QuantityInfo {
                name: "M_robust",
                description: "barycentric mass of the robust Laplacian: half the tufted cover's barycentric mass (robust_laplacian.mesh_laplacian's M)",
                rows: "vertices",
                columns: "vertices",
                convention: "nonnegative diagonal, sums to the mollified area",
                integration: "weak (integrated)",
                uses_mass: false,
                sparse: true,
                symmetric: true,
            },
        }
    }

    /// The quantity computed for this one under the Laplacian `kind` of an export
    /// ([`ExportOptions::laplacian`](super::ExportOptions::laplacian)): with
    /// [`LaplacianKind::Cotan`] itself; with an intrinsic kind, L is that kind's L (`L_idt` or
    /// `L_robust`), M and ⋆0 its mass, and the quantities of the mesh itself (d0, d1, ⋆2,
    /// ⋆2⁻¹, V, F, E, the angle defects, face areas and normals, the named intrinsic
    /// operators) are themselves.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] (argument `laplacian`) for a quantity built on the mesh's
    /// cotan weights or mass (⋆0⁻¹, ⋆1, ⋆1⁻¹, Δ1, Δ2, G, D, `M_galerkin`, `area`, the
    /// curvatures) under an intrinsic kind.
    pub fn under(&self, kind: LaplacianKind) -> Result<Quantity> {
        use Quantity as Q;
        let (l, m) = match kind {
            LaplacianKind::Cotan => return Ok(*self),
            LaplacianKind::IntrinsicDelaunay => (Q::LIdt, Q::MIdt),
            LaplacianKind::Robust => (Q::LRobust, Q::MRobust),
        };
        match self {
            Q::L => Ok(l),
            Q::M | Q::Star0 => Ok(m),
            Q::D0
            | Q::D1
            | Q::Star2
            | Q::Star2Inv
            | Q::V
            | Q::F
            | Q::E
            | Q::AngleDefect
            | Q::FaceArea
            | Q::FaceNormal
            | Q::LIdt
            | Q::MIdt
            | Q::LRobust
            | Q::MRobust => Ok(*self),
            _ => Err(Error::arg(
                "laplacian",
                format!(
                    "{} is built on the mesh's cotan weights or mass; with the {kind} Laplacian an export writes L, M and star0 of that Laplacian and the mesh's own d0, d1, star2, star2_inv, V, F, E, angle_defect, face_area, face_normal",
                    self.name()
                ),
            )),
        }
    }

    /// The facts of the file an export under the Laplacian `kind` with the mass `mass` writes
    /// for this quantity: those of the quantity computed ([`Quantity::under`]) under this
    /// one's name; for M and ⋆0 under an intrinsic kind, the description names the mass kind
    /// (`M_idt` and `M_robust` named themselves are always the barycentric mass).
    ///
    /// # Errors
    /// As [`Quantity::under`].
    pub fn info_under(&self, kind: LaplacianKind, mass: MassKind) -> Result<QuantityInfo> {
        use LaplacianKind as K;
        use MassKind as Mk;
        let computed = self.under(kind)?;
        let mut info = QuantityInfo {
            name: self.name(),
            ..computed.info()
        };
        if computed != *self && matches!(computed, Quantity::MIdt | Quantity::MRobust) {
            info.description = match (kind, mass) {
                (K::Robust, Mk::Barycentric) => Quantity::MRobust.info().description,
                (K::Robust, Mk::Mixed) => {
                    "mixed Voronoi mass of the robust Laplacian: half the tufted cover's mixed mass (Meyer et al. 2003 on the intrinsic triangles: circumcentric shares on non-obtuse ones, A/2 to an obtuse corner and A/4 to the others)"
                }
                (K::Robust, Mk::Circumcentric) => {
                    "circumcentric mass of the robust Laplacian: half the tufted cover's circumcentric mass, the Voronoi cell areas of its intrinsic Delaunay triangulation, 1/4 sum_j w_ij l_ij^2"
                }
                (_, Mk::Barycentric) => Quantity::MIdt.info().description,
                (_, Mk::Mixed) => {
                    "mixed Voronoi mass (Meyer et al. 2003) of the intrinsic Delaunay triangulation: circumcentric shares on non-obtuse intrinsic triangles, A/2 to an obtuse corner and A/4 to the others"
                }
                (_, Mk::Circumcentric) => {
                    "circumcentric mass of the intrinsic Delaunay triangulation: the Voronoi cell areas, 1/4 sum_j w_ij l_ij^2"
                }
            };
            if mass == Mk::Circumcentric {
                info.convention = match kind {
                    K::Robust => {
                        "diagonal, sums to the mollified area; nonnegative up to the flip tolerance (every edge of the cover is Delaunay)"
                    }
                    _ => {
                        "diagonal, sums to the area; nonnegative up to the flip tolerance where every edge at the vertex flips, possibly negative at a vertex on a boundary or kept non-manifold edge (one cotangent)"
                    }
                };
            }
        }
        Ok(info)
    }

    /// The mass kind of a quantity that is always of one kind: [`MassKind::Barycentric`] for
    /// `M_idt` and `M_robust`.
    pub fn fixed_mass(&self) -> Option<MassKind> {
        matches!(self, Quantity::MIdt | Quantity::MRobust).then_some(MassKind::Barycentric)
    }

    /// Whether L's choice ([`Quantity::under`]) changes this quantity: L, M and ⋆0.
    pub fn follows_laplacian(&self) -> bool {
        matches!(self, Quantity::L | Quantity::M | Quantity::Star0)
    }

    /// The name on the command line (`L`, `M_galerkin`, `star1_inv`, `angle_defect`, ...).
    pub fn name(&self) -> &'static str {
        self.info().name
    }

    /// Parse a comma-separated list of names, or `all`. Repeats are written once.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming an unknown operator and listing the known ones.
    pub fn parse_list(list: &str) -> Result<Vec<Quantity>> {
        Ok(Quantity::parse_requests(list)?
            .into_iter()
            .map(|r| r.quantity)
            .collect())
    }

    /// Parse a comma-separated list of names, or `all`, recording which quantities were named
    /// (required) and which come only from `all` (written when defined on the mesh, skipped
    /// otherwise; see [`export_requests`](super::export_requests)). Repeats are written once; a name given both ways
    /// is required.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming an unknown operator and listing the known ones.
    pub fn parse_requests(list: &str) -> Result<Vec<Request>> {
        let mut out: Vec<Request> = Vec::new();
        for name in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (found, required): (Vec<Quantity>, bool) = if name == "all" {
                (Quantity::ALL.to_vec(), false)
            } else {
                (vec![name.parse()?], true)
            };
            for q in found {
                match out.iter_mut().find(|r| r.quantity == q) {
                    Some(r) => r.required |= required,
                    None => out.push(Request {
                        quantity: q,
                        required,
                    }),
                }
            }
        }
        if out.is_empty() {
            return Err(Error::arg("ops", "no operator named"));
        }
        Ok(out)
    }
}

/// One quantity asked of [`export_requests`](super::export_requests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Request {
    /// What to write.
    pub quantity: Quantity,
    /// Named explicitly: a quantity not defined on the mesh (an inverse star with a zero
    /// diagonal entry) is an error. Otherwise (from `all`) it is skipped and listed in
    /// [`Manifest::skipped`](super::Manifest::skipped).
    pub required: bool,
}

impl FromStr for Quantity {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let every = || Quantity::ALL.into_iter().chain(Quantity::INTRINSIC);
        every().find(|q| q.name() == s).ok_or_else(|| {
            let known: Vec<&str> = every().map(|q| q.name()).collect();
            Error::arg(
                "ops",
                format!("unknown operator {s:?} (known: {}, all)", known.join(", ")),
            )
        })
    }
}
