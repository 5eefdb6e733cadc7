use super::triangle;
use crate::error::{Error, Location, Result};
use crate::mesh::TriMesh;
use crate::slices::filled;
use crate::topology::Topology;
use glam::DVec3;
use rayon::prelude::*;

/// What to do with degenerate (zero-area) triangles, whose cotangents are infinite.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum DegeneratePolicy {
    /// Refuse: [`Measures::new`] returns [`Error::DegenerateFaces`] naming them. The default.
    #[default]
    Error,
    /// Treat each degenerate triangle as absent: zero area, zero cotangents.
    Drop,
    /// Clamp every cotangent to `[-max, max]` (a NaN from 0/0 becomes 0); areas stay as computed.
    Clamp(f64),
}

impl DegeneratePolicy {
    /// The bound used by `--degenerate clamp` in the CLI.
    pub const DEFAULT_CLAMP: f64 = 1e5;

    /// The names [`FromStr`](std::str::FromStr) takes: `error`, `drop`, `clamp` (with
    /// [`DegeneratePolicy::DEFAULT_CLAMP`]).
    pub const NAMES: &'static [&'static str] = &["error", "drop", "clamp"];

    /// `error`, `drop` or `clamp` (whatever the bound).
    pub fn name(&self) -> &'static str {
        match self {
            DegeneratePolicy::Error => "error",
            DegeneratePolicy::Drop => "drop",
            DegeneratePolicy::Clamp(_) => "clamp",
        }
    }

    /// A short name for reports: `error`, `drop` or `clamp(1e5)`.
    pub fn describe(&self) -> String {
        match self {
            DegeneratePolicy::Error => "error".into(),
            DegeneratePolicy::Drop => "drop".into(),
            DegeneratePolicy::Clamp(m) => format!("clamp({m:e})"),
        }
    }
}

/// [`DegeneratePolicy::describe`]: `error`, `drop`, `clamp(1e5)`.
impl std::fmt::Display for DegeneratePolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}

/// `error`, `drop`, or `clamp` (bound [`DegeneratePolicy::DEFAULT_CLAMP`]).
impl std::str::FromStr for DegeneratePolicy {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "error" => Ok(DegeneratePolicy::Error),
            "drop" => Ok(DegeneratePolicy::Drop),
            "clamp" => Ok(DegeneratePolicy::Clamp(DegeneratePolicy::DEFAULT_CLAMP)),
            _ => Err(Error::arg(
                "degenerate",
                format!("unknown policy {s:?} (expected error, drop or clamp)"),
            )),
        }
    }
}

/// What [`face_cotangents`] found about a face.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum FaceStatus {
    /// A face of non-zero area whose $2A$ and squared edge lengths are normal f64 numbers.
    Valid,
    /// Degenerate ([`triangle::is_degenerate`]): handled by the policy.
    Degenerate,
    /// Not degenerate, but its $2A$ or a squared edge length lies outside f64's normal range
    /// (above about $1.8\cdot10^{308}$, or $2A$ below about $2.2\cdot10^{-308}$): its cotangents
    /// are right (they are scale-free), its area cannot be represented.
    Unrepresentable,
}

/// One face's twice-area $2A$ and corner cotangents $\cot\theta_k = d_k / 2A$ after `policy`,
/// and its [`FaceStatus`]: the per-face step of [`Measures::new`], shared with every path that
/// needs cotangents without the whole `Measures` (so all give the same bits).
///
/// A degenerate face gives `(0, [0; 3])` under [`DegeneratePolicy::Error`] and
/// [`DegeneratePolicy::Drop`], and its cotangents clamped to `[-max, max]` (NaN → 0) under
/// [`DegeneratePolicy::Clamp`]; never an infinity or a NaN.
///
/// Scale-invariant: the cotangents and the degenerate test ($2A \le 10^{-14}\ell_{\max}^2$)
/// depend only on the triangle's shape, at any scale of the coordinates. The direct formulas
/// are used whenever $\ell_{\max}^2$ and $(2A)^2$ lie in [[`triangle::SQUARED_NORM_MIN`],
/// [`triangle::SQUARED_NORM_MAX`]] (four comparisons more than before, the same bits); outside
/// (coordinates beyond about $10^{\pm 75}$, or a degenerate face) the edge vectors are first
/// scaled by an exact power of two.
#[inline]
pub(crate) fn face_cotangents(
    p: &[DVec3; 3],
    policy: DegeneratePolicy,
) -> (f64, [f64; 3], FaceStatus) {
    face_cotangents_direct(p, policy).unwrap_or_else(|| face_cotangents_scaled(p, policy))
}

/// [`face_cotangents`] where the direct formulas apply, `None` where the face must be scaled
/// first ([`face_cotangents`] then does): for loops over many faces, which call this and keep
/// the scaled path out of the loop (a call there, even one never taken, made the face loop of
/// [`Measures::new`] half as fast again: the vector registers it needs are caller-saved).
#[inline(always)]
pub(crate) fn face_cotangents_direct(
    p: &[DVec3; 3],
    policy: DegeneratePolicy,
) -> Option<(f64, [f64; 3], FaceStatus)> {
    // Edge vectors and lengths once, for the three kernels that use them.
    let e = triangle::edge_vectors(p);
    let l2 = e.map(|v| v.length_squared());
    let n2 = triangle::area_vector_from_edges(&e, &l2).length_squared();
    let lmax = l2[0].max(l2[1]).max(l2[2]);
    let range = triangle::SQUARED_NORM_MIN..=triangle::SQUARED_NORM_MAX;
    if !(range.contains(&n2) && range.contains(&lmax)) {
        return None;
    }
    let a2 = n2.sqrt();
    let dots = triangle::corner_dots_from_edges(&e);
    // As triangle::is_degenerate_from (a2 and lmax are finite here).
    if a2 > triangle::DEGENERATE_TOLERANCE * lmax {
        let inv = 1.0 / a2;
        return Some((a2, dots.map(|d| d * inv), FaceStatus::Valid));
    }
    Some(degenerate_face(a2, dots, policy))
}

/// A degenerate face under `policy`, from its $2A$ and corner dot products (of the same scale).
#[inline]
fn degenerate_face(
    a2: f64,
    dots: [f64; 3],
    policy: DegeneratePolicy,
) -> (f64, [f64; 3], FaceStatus) {
    match policy {
        DegeneratePolicy::Error | DegeneratePolicy::Drop => (0.0, [0.0; 3], FaceStatus::Degenerate),
        DegeneratePolicy::Clamp(m) => (
            a2,
            dots.map(|d| {
                let c = d / a2;
                if c.is_nan() { 0.0 } else { c.clamp(-m, m) }
            }),
            FaceStatus::Degenerate,
        ),
    }
}

/// [`face_cotangents`] for a face whose squared lengths fall outside the direct range: the same
/// formulas on the edge vectors scaled by $2^{-k}$ (exact), $2^k$ the magnitude of the largest
/// coordinate difference; $2A$ is scaled back by $4^k$.
#[cold]
#[inline(never)]
fn face_cotangents_scaled(p: &[DVec3; 3], policy: DegeneratePolicy) -> (f64, [f64; 3], FaceStatus) {
    let Some(f) = ScaledFace::new(&triangle::edge_vectors(p)) else {
        // A coordinate difference overflows (or a coordinate is not finite).
        return (0.0, [0.0; 3], FaceStatus::Unrepresentable);
    };
    if f.up == 0.0 {
        // Three coincident corners.
        return degenerate_face(0.0, [0.0; 3], policy);
    }
    let dots = triangle::corner_dots_from_edges(&f.edges);
    // Back to the face's own scale (two factors: 4^k alone may not be representable).
    let a2 = f.a2 * f.up * f.up;
    if triangle::is_degenerate_from(f.a2, f.l2) {
        return match degenerate_face(f.a2, dots, policy) {
            (_, cot, status) if matches!(policy, DegeneratePolicy::Clamp(_)) => {
                if a2.is_finite() {
                    (a2, cot, status)
                } else {
                    (0.0, cot, FaceStatus::Unrepresentable)
                }
            }
            dropped => dropped,
        };
    }
    let inv = 1.0 / f.a2;
    let cot = dots.map(|d| d * inv);
    let lmax = f.l2[0].max(f.l2[1]).max(f.l2[2]) * f.up * f.up;
    if a2.is_finite() && a2 >= f64::MIN_POSITIVE && lmax.is_finite() {
        (a2, cot, FaceStatus::Valid)
    } else {
        (0.0, cot, FaceStatus::Unrepresentable)
    }
}

/// A face's edge vectors scaled by $2^{-k}$ (exact), with $2^k$ = `up` the magnitude of its
/// largest coordinate difference, and their squared lengths and $2A$ at that scale.
struct ScaledFace {
    k: i32,
    up: f64,
    edges: [DVec3; 3],
    l2: [f64; 3],
    a2: f64,
}

impl ScaledFace {
    /// `None` when a coordinate difference is not finite; `up` = 0 when all corners coincide.
    fn new(e: &[DVec3; 3]) -> Option<ScaledFace> {
        let m = e[0].abs().max(e[1].abs()).max(e[2].abs()).max_element();
        if !m.is_finite() {
            return None;
        }
        if m == 0.0 {
            let z = [DVec3::ZERO; 3];
            return Some(ScaledFace {
                k: 0,
                up: 0.0,
                edges: z,
                l2: [0.0; 3],
                a2: 0.0,
            });
        }
        let (k, up) = triangle::power_of_two_scale(m);
        let edges = e.map(|v| v * (1.0 / up));
        let l2 = edges.map(|v| v.length_squared());
        let a2 = triangle::area_vector_from_edges(&edges, &l2).length();
        Some(ScaledFace {
            k,
            up,
            edges,
            l2,
            a2,
        })
    }
}

/// What [`Measures::new`] says about a face whose area is not representable: twice its area as
/// a power of ten, recomputed at a safe scale (for the error message only).
fn unrepresentable_area_text(p: &[DVec3; 3]) -> String {
    let Some(f) = ScaledFace::new(&triangle::edge_vectors(p)) else {
        return "a coordinate difference of its corners overflows f64".into();
    };
    let scale = 2.0 * f.k as f64 * std::f64::consts::LOG10_2;
    let log10 = f.a2.log10() + scale;
    let lmax_log10 = f.l2[0].max(f.l2[1]).max(f.l2[2]).log10() + scale;
    if log10 > 0.0 || lmax_log10 > 300.0 {
        format!(
            "its area (2A ≈ 1e{log10:.0}, longest edge² ≈ 1e{lmax_log10:.0}) overflows f64 (largest 1.8e308); scale the coordinates down"
        )
    } else {
        format!(
            "its area (2A ≈ 1e{log10:.0}) is below f64's normal range (smallest 2.2e-308); scale the coordinates up"
        )
    }
}

/// The per-face areas of a mesh under a degenerate-face policy: what [`Measures`] holds apart
/// from the corner cotangents. Jobs that have the positions at hand (the curvature job, L and
/// the masses of a [`crate::Surface`]) recompute each face's cotangents where they use them
/// ([`FaceAreas::cotangents`]: the same bits as the table of [`Measures`]) instead of keeping
/// three per face.
///
/// Rebuild it (one pass over the faces) whenever positions move.
#[derive(Debug, Clone)]
pub struct FaceAreas {
    /// Twice the area of each face, $2A_f$ (zero for a dropped degenerate face).
    pub double_areas: Vec<f64>,
    /// Faces found degenerate by [`triangle::is_degenerate`], whatever the policy.
    pub degenerate_faces: Vec<u32>,
    /// The policy that was applied.
    pub policy: DegeneratePolicy,
}

/// The per-face quantities every operator is built from, for one set of positions: the
/// [`FaceAreas`] (reached through `Deref`: `measures.double_areas`) and the corner cotangents.
///
/// The cotangents need not come from positions: a caller may build `Measures` from intrinsic
/// data (edge lengths, a flat metric) and every operator that takes `&Measures` uses them as
/// given.
///
/// Rebuild it (it is cheap: one pass over the faces) whenever positions move. Nothing in it is
/// derived lazily, so it cannot go stale.
#[derive(Debug, Clone)]
pub struct Measures {
    /// The faces' areas, degenerate faces and policy.
    pub areas: FaceAreas,
    /// Cotangent of the angle at each corner of each face (zero for a dropped degenerate face).
    pub cotangents: Vec<[f64; 3]>,
}

impl std::ops::Deref for Measures {
    type Target = FaceAreas;
    fn deref(&self) -> &FaceAreas {
        &self.areas
    }
}

impl Measures {
    /// Compute areas and cotangents of every face of `mesh`.
    ///
    /// Scale-invariant: which faces are degenerate and every cotangent depend only on the
    /// shapes of the triangles, whatever the magnitude of the coordinates; every area is that of
    /// the face to full precision wherever it is a normal f64 number.
    ///
    /// # Errors
    /// Those of [`FaceAreas::new`].
    pub fn new(mesh: &TriMesh, policy: DegeneratePolicy) -> Result<Measures> {
        let mut cotangents = filled(mesh.n_faces(), [0.0; 3]);
        let areas = measure_faces(mesh, policy, Some(&mut cotangents))?;
        Ok(Measures { areas, cotangents })
    }
}

impl FaceAreas {
    /// Compute the area of every face of `mesh` and find its degenerate faces (the face pass of
    /// [`Measures::new`], without storing the cotangents).
    ///
    /// # Errors
    /// [`Error::InvalidMesh`] naming the first face whose area cannot be represented: twice its
    /// area or a squared edge length above `f64::MAX` (coordinates beyond about $10^{154}$), or
    /// a non-degenerate face whose $2A$ is below `f64::MIN_POSITIVE` (coordinates below about
    /// $10^{-154}$), or a coordinate difference that overflows; nothing is silently infinite or
    /// zero. [`Error::DegenerateFaces`] when some face is degenerate and `policy` is
    /// [`DegeneratePolicy::Error`].
    pub fn new(mesh: &TriMesh, policy: DegeneratePolicy) -> Result<FaceAreas> {
        measure_faces(mesh, policy, None)
    }

    /// The corner cotangents $\cot\theta_k$ of face `f` of `mesh`, the mesh these areas were
    /// computed from, after the policy: recomputed from its positions, bit for bit the row
    /// [`Measures::new`] stores: the corner dots over the stored 2A on the faces the direct
    /// kernel finds valid, the full kernel on every other face.
    #[inline(always)]
    pub fn cotangents(&self, mesh: &TriMesh, f: usize) -> [f64; 3] {
        self.cotangents_at(mesh, f, &mesh.corners(f))
    }

    /// [`FaceAreas::cotangents`] of face `f` given its corners `p` (for a caller that has them
    /// for other work too).
    #[inline(always)]
    fn cotangents_at(&self, mesh: &TriMesh, f: usize, p: &[DVec3; 3]) -> [f64; 3] {
        let e = triangle::edge_vectors(p);
        let l2 = e.map(|v| v.length_squared());
        self.cotangents_from(mesh, f, &l2, triangle::corner_dots_from_edges(&e))
    }

    /// The cotangents of face `f` from the squared lengths `l2` of its
    /// [`triangle::edge_vectors`] and its corner dots `dots`
    /// ([`triangle::corner_dots_from_edges`]), which the caller has: the same bits as
    /// [`Measures::new`]'s row, without its cross product and square root on the faces
    /// [`face_cotangents_direct`] finds valid (`dots` over the stored $2A$; every other face
    /// takes the full kernel, [`face_cotangents`]).
    #[inline(always)]
    pub(crate) fn cotangents_from(
        &self,
        mesh: &TriMesh,
        f: usize,
        l2: &[f64; 3],
        dots: [f64; 3],
    ) -> [f64; 3] {
        let a2 = self.double_areas[f];
        if direct_valid(a2, l2) {
            let inv = 1.0 / a2;
            dots.map(|d| d * inv)
        } else {
            self.cotangents_out_of_line(mesh, f)
        }
    }

    /// The cotangents of every face of `mesh` (F rows, [`FaceAreas::cotangents`]): bit for bit
    /// the table [`Measures::new`] stores, for a job that needs it for a while (the cotan
    /// weights gather each edge's two faces' rows).
    pub fn cotangent_table(&self, mesh: &TriMesh) -> Vec<[f64; 3]> {
        self.cotangent_table_with(mesh, |_, _, _| (0.0, 0)).0
    }

    /// [`FaceAreas::cotangent_table`] (the same table), and in the same pass over the faces
    /// the sums of `visit(f, corners, cotangents)` = (x, n) over every face: the x's summed as
    /// [`sum_blocked`](super::scatter::sum_blocked) sums (the same bits: the same blocks, each
    /// in face order, then the blocks in order), the n's exactly. For a job that needs a
    /// per-face sum besides the table, without a second pass over the faces' corners.
    pub(crate) fn cotangent_table_with(
        &self,
        mesh: &TriMesh,
        visit: impl Fn(usize, &[DVec3; 3], &[f64; 3]) -> (f64, usize) + Sync,
    ) -> (Vec<[f64; 3]>, f64, usize) {
        const BLOCK: usize = super::scatter::SUM_BLOCK;
        let nf = mesh.n_faces();
        let mut table: Vec<[f64; 3]> = Vec::with_capacity(nf);
        let blocks: Vec<(f64, usize)> = table.spare_capacity_mut()[..nf]
            .par_chunks_mut(BLOCK)
            .enumerate()
            .map(|(b, rows)| {
                let mut count = 0;
                let sum: f64 = rows
                    .iter_mut()
                    .enumerate()
                    .map(|(i, row)| {
                        let f = b * BLOCK + i;
                        let p = mesh.corners(f);
                        let cot = self.cotangents_at(mesh, f, &p);
                        row.write(cot);
                        let (x, n) = visit(f, &p, &cot);
                        count += n;
                        x
                    })
                    .sum();
                (sum, count)
            })
            .collect();
        // SAFETY: each block's `sum` above ran its iterator to the end, writing every one of
        // the first nf slots (a panic leaves `table` empty).
        unsafe { table.set_len(nf) };
        let sum = blocks.iter().map(|b| b.0).sum();
        (table, sum, blocks.iter().map(|b| b.1).sum())
    }

    /// The full kernel, [`face_cotangents`], out of the callers' loops (see
    /// [`face_cotangents_direct`]).
    #[cold]
    #[inline(never)]
    fn cotangents_out_of_line(&self, mesh: &TriMesh, f: usize) -> [f64; 3] {
        face_cotangents(&mesh.corners(f), self.policy).1
    }

    /// Whether face `f` takes part (it is not a dropped degenerate face). Under
    /// [`DegeneratePolicy::Drop`] a face has $2A_f = 0$ exactly when it was dropped: a kept
    /// face is not degenerate, so $2A_f > 0$, and one whose area underflows is an error.
    #[inline]
    pub fn is_active(&self, f: usize) -> bool {
        !(self.policy == DegeneratePolicy::Drop && self.double_areas[f] == 0.0)
    }

    /// Whether some face was dropped (policy [`DegeneratePolicy::Drop`] and a degenerate face).
    #[inline]
    pub fn any_dropped(&self) -> bool {
        self.policy == DegeneratePolicy::Drop && !self.degenerate_faces.is_empty()
    }

    /// Whether face `f` was found degenerate (it is in `degenerate_faces`), whatever the policy.
    #[inline]
    pub fn is_degenerate(&self, f: usize) -> bool {
        self.degenerate_faces.binary_search(&(f as u32)).is_ok()
    }

    /// Total area $\sum_f A_f$ (each face's half of $2A_f$ summed, so that the total does not
    /// overflow before the area itself does).
    pub fn total_area(&self) -> f64 {
        super::scatter::sum_blocked(self.double_areas.len(), |f| 0.5 * self.double_areas[f])
    }
}

/// Whether a face with stored $2A$ `a2` and squared edge lengths `l2` is one that
/// [`face_cotangents_direct`] found valid, so that its cotangents are its corner dots times
/// `1.0 / a2`: its longest edge² in the direct range, not degenerate, and `a2` within
/// $[2^{-499}, 2^{499}]$. The last implies that its $(2A)^2$ was in the direct range
/// $[2^{-1000}, 2^{1000}]$ (a face outside it has a stored $2A$ near the root of its $(2A)^2$,
/// below $2^{-500}$ or above $2^{500}$, give or take rounding; a dropped face has 0). Faces
/// this misses take the full path, which gives the same bits anyway.
#[inline(always)]
fn direct_valid(a2: f64, l2: &[f64; 3]) -> bool {
    const A2_MIN: f64 = f64::from_bits((1023 - 499) << 52);
    const A2_MAX: f64 = f64::from_bits((1023 + 499) << 52);
    let lmax = l2[0].max(l2[1]).max(l2[2]);
    (triangle::SQUARED_NORM_MIN..=triangle::SQUARED_NORM_MAX).contains(&lmax)
        && (A2_MIN..=A2_MAX).contains(&a2)
        && a2 > triangle::DEGENERATE_TOLERANCE * lmax
}

/// The face pass of [`FaceAreas::new`] and [`Measures::new`]: each face's $2A$ (and its
/// cotangents into `cotangents` when given), the degenerate faces, and the errors.
fn measure_faces(
    mesh: &TriMesh,
    policy: DegeneratePolicy,
    cotangents: Option<&mut [[f64; 3]]>,
) -> Result<FaceAreas> {
    let nf = mesh.n_faces();
    let mut double_areas = filled(nf, 0.0);
    let degenerate = std::sync::Mutex::new(Vec::new());
    const CHUNK: usize = 4096;
    let chunk = |c: usize, da: &mut [f64], mut ct: Option<&mut [[f64; 3]]>| {
        let mut bad = Vec::new();
        let mut scaled = Vec::new();
        for i in 0..da.len() {
            let f = c * CHUNK + i;
            let Some((a2, cot, status)) = face_cotangents_direct(&mesh.corners(f), policy) else {
                scaled.push(i);
                continue;
            };
            if status != FaceStatus::Valid {
                bad.push((f as u32, status));
            }
            da[i] = a2;
            if let Some(ct) = ct.as_deref_mut() {
                ct[i] = cot;
            }
        }
        // The faces out of the direct range, after the loop (see face_cotangents_direct).
        for i in scaled {
            let f = c * CHUNK + i;
            let (a2, cot, status) = face_cotangents(&mesh.corners(f), policy);
            if status != FaceStatus::Valid {
                bad.push((f as u32, status));
            }
            da[i] = a2;
            if let Some(ct) = ct.as_deref_mut() {
                ct[i] = cot;
            }
        }
        if !bad.is_empty() {
            degenerate.lock().unwrap().extend(bad);
        }
    };
    match cotangents {
        Some(cot) => double_areas
            .par_chunks_mut(CHUNK)
            .zip(cot.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (da, ct))| chunk(c, da, Some(ct))),
        None => double_areas
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, da)| chunk(c, da, None)),
    }
    let mut flagged = degenerate.into_inner().unwrap();
    flagged.sort_unstable_by_key(|b| b.0);
    if let Some(&(f, _)) = flagged.iter().find(|b| b.1 == FaceStatus::Unrepresentable) {
        let f = f as usize;
        return Err(Error::invalid(
            Location::Face(f),
            unrepresentable_area_text(&mesh.corners(f)),
        ));
    }
    let degenerate_faces: Vec<u32> = flagged.into_iter().map(|b| b.0).collect();
    if policy == DegeneratePolicy::Error && !degenerate_faces.is_empty() {
        return Err(Error::DegenerateFaces {
            faces: degenerate_faces.iter().map(|&f| f as usize).collect(),
        });
    }
    Ok(FaceAreas {
        double_areas,
        degenerate_faces,
        policy,
    })
}

/// Area of every face, $A_f = \tfrac12\lVert (p_1-p_0)\times(p_2-p_0)\rVert$.
pub fn face_areas(mesh: &TriMesh) -> Vec<f64> {
    (0..mesh.n_faces())
        .into_par_iter()
        .map(|f| triangle::area(&mesh.corners(f)))
        .collect()
}

/// Total surface area $\sum_f A_f$ (summed in a fixed order: the same bits on any number of
/// threads).
pub fn total_area(mesh: &TriMesh) -> f64 {
    super::scatter::sum_blocked(mesh.n_faces(), |f| triangle::area(&mesh.corners(f)))
}

/// Signed enclosed volume by the divergence theorem, $\tfrac16\sum_f p_0\cdot(p_1\times p_2)$.
///
/// Positive for a closed mesh with outward orientation; meaningful only for a closed mesh
/// (on an open one it depends on the origin).
pub fn enclosed_volume(mesh: &TriMesh) -> f64 {
    super::scatter::sum_blocked(mesh.n_faces(), |f| {
        let [a, b, c] = mesh.corners(f);
        a.dot(b.cross(c))
    }) / 6.0
}

/// Signed dihedral angle of each edge, the interior angle between its two faces: π on a flat
/// edge, less than π on a convex edge, more than π on a reflex (concave) edge.
///
/// Defined on edges with exactly two consistently oriented faces; on any other edge (boundary,
/// non-manifold, inconsistent orientation) the value is π (no bend), so that the turning angle is
/// zero there.
pub fn dihedral_angles(mesh: &TriMesh, topo: &Topology) -> Vec<f64> {
    turning_angles(mesh, topo)
        .into_iter()
        .map(|psi| std::f64::consts::PI - psi)
        .collect()
}

/// Turning angle of each edge, $\psi_e = \pi - \text{dihedral angle}$: the signed angle between
/// the two face normals, positive on convex edges, negative on reflex edges, zero on flat ones.
///
/// $\psi_e = \operatorname{atan2}\big((n_1\times n_2)\cdot\hat e,\; n_1\cdot n_2\big)$ with $\hat e$
/// the edge direction as face 1 traverses it, in $(-\pi, \pi]$. Zero on edges without exactly two
/// consistently oriented faces (see [`dihedral_angles`]). The per-edge formula, including the
/// rule for edges folded back onto themselves, is [`triangle::turning_angle`].
pub fn turning_angles(mesh: &TriMesh, topo: &Topology) -> Vec<f64> {
    per_edge_turning(mesh, topo, |psi, _| psi)
}

/// `f(ψ_e, |e|)` for every edge, with ψ_e the turning angle of [`turning_angles`] (0 on edges
/// without two consistently oriented faces) and |e| the edge's length ([`triangle::norm`]).
pub(crate) fn per_edge_turning(
    mesh: &TriMesh,
    topo: &Topology,
    f: impl Fn(f64, f64) -> f64 + Sync,
) -> Vec<f64> {
    let turning = EdgeTurning::new(mesh, topo, None, Vec::new());
    // Zeroed pages (no fill pass): every slot is written below.
    let mut out = vec![0.0; topo.n_edges()];
    out.par_chunks_mut(LANES)
        .enumerate()
        .with_min_len(1024)
        .for_each(|(c, out)| {
            let (psi, length) = turning.lanes(c * LANES, out.len());
            for (k, o) in out.iter_mut().enumerate() {
                *o = f(psi[k], length[k]);
            }
        });
    out
}

/// $\sum_e f(e, \psi_e, |e|)$ summed as [`super::scatter::sum_blocked`] sums (the same bits as
/// summing the vector of [`per_edge_turning`]), without storing the per-edge values. With
/// `measures` whose policy dropped faces, ψ_e is taken over the faces that take part
/// ([`FaceAreas::is_active`]): an edge whose two remaining faces are consistently oriented gets
/// their turning angle, whatever dropped faces it also had.
///
/// `scratch`, a buffer of F rows the caller no longer needs, holds the per-face normals instead
/// of a new allocation (36 MB at 1.5M faces that are not written for the first time); a
/// buffer of any other length is dropped and the normals get their own.
pub(crate) fn sum_edge_turning(
    mesh: &TriMesh,
    topo: &Topology,
    measures: Option<&FaceAreas>,
    scratch: Vec<[f64; 3]>,
    f: impl Fn(usize, f64, f64) -> f64 + Sync,
) -> f64 {
    let measures = measures.filter(|m| m.any_dropped());
    let turning = EdgeTurning::new(mesh, topo, measures, scratch);
    super::scatter::sum_blocked_lanes::<LANES>(topo.n_edges(), |e, m| {
        let (psi, length) = turning.lanes(e, m);
        std::array::from_fn(|k| {
            if k < m {
                f(e + k, psi[k], length[k])
            } else {
                0.0
            }
        })
    })
}

/// Edges whose turning angles [`EdgeTurning::lanes`] takes at once.
const LANES: usize = 4;

/// How many edges ahead [`EdgeTurning::sin_cos`] prefetches.
const AHEAD: usize = 16;

/// The map e ↦ (ψ_e, |e|) of [`per_edge_turning`]: the per-face unit normals it
/// reads (each serves three edges: computed once), and what it needs to find an edge's faces.
/// A concrete type, so that the per-edge kernel of its callers inlines into the edge loop.
struct EdgeTurning<'a> {
    mesh: &'a TriMesh,
    topo: &'a Topology,
    /// Over the active faces of these measures when given.
    dropped: Option<&'a FaceAreas>,
    normals: Vec<[f64; 3]>,
}

impl<'a> EdgeTurning<'a> {
    fn new(
        mesh: &'a TriMesh,
        topo: &'a Topology,
        dropped: Option<&'a FaceAreas>,
        mut scratch: Vec<[f64; 3]>,
    ) -> EdgeTurning<'a> {
        let normal = |f: usize| triangle::unit_normal(&mesh.corners(f)).to_array();
        let normals = if scratch.len() == mesh.n_faces() {
            scratch
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(f, n)| *n = normal(f));
            scratch
        } else {
            (0..mesh.n_faces())
                .into_par_iter()
                .with_min_len(4096)
                .map(normal)
                .collect()
        };
        EdgeTurning {
            mesh,
            topo,
            dropped,
            normals,
        }
    }

    /// ψ_e and |e| ([`triangle::norm`]) of the `m` ≤ [`LANES`] edges from `e` on (lanes from
    /// `m` on hold nothing): their (sin ψ, cos ψ) one by one, then the angles in vector lanes
    /// ([`angle::atan2_lanes`](super::angle::atan2_lanes), the same bits as one by one).
    #[inline(always)]
    fn lanes(&self, e: usize, m: usize) -> ([f64; LANES], [f64; LANES]) {
        let (mut sin, mut cos, mut length) = ([0.0; LANES], [1.0; LANES], [0.0; LANES]);
        for k in 0..m {
            [sin[k], cos[k], length[k]] = self.sin_cos(e + k);
        }
        (super::angle::atan2_lanes(sin, cos), length)
    }

    /// (sin ψ_e, cos ψ_e) of [`triangle::turning_sin_cos`], or (0, 1) (whose angle is +0) on an
    /// edge without two consistently oriented faces, and the edge's length.
    #[inline(always)]
    fn sin_cos(&self, e: usize) -> [f64; 3] {
        let (mesh, topo, normals) = (self.mesh, self.topo, &self.normals);
        // The gathers below miss the cache on large meshes: start fetching those of an edge
        // AHEAD places on (callers walk edges in increasing order within a block).
        let ahead = e + AHEAD;
        if ahead < topo.n_edges() {
            for &h in topo.edge_half_edges(ahead) {
                let f = (h / 3) as usize;
                crate::memory::prefetch(&normals[f..]);
                crate::memory::prefetch(&topo.face_edge_signs[f..]);
            }
            crate::memory::prefetch(&mesh.positions[topo.edges[ahead][1] as usize..]);
        }
        let [a, b] = topo.edges[e];
        let edge = mesh.positions[b as usize] - mesh.positions[a as usize];
        let l2 = edge.length_squared();
        let (sqrt_l2, length) = (l2.sqrt(), triangle::norm_from_squared(edge, l2));
        let flat = [0.0, 1.0, length];
        let hs = topo.edge_half_edges(e);
        let (h1, h2) = match self.dropped {
            None if hs.len() == 2 => (hs[0], hs[1]),
            None => return flat,
            Some(m) => {
                let mut it = hs
                    .iter()
                    .copied()
                    .filter(|&h| m.is_active((h / 3) as usize));
                match (it.next(), it.next(), it.next()) {
                    (Some(h1), Some(h2), None) => (h1, h2),
                    _ => return flat,
                }
            }
        };
        let (f1, k1) = ((h1 / 3) as usize, (h1 % 3) as usize);
        let (f2, k2) = ((h2 / 3) as usize, (h2 % 3) as usize);
        let s1 = topo.face_edge_signs[f1][k1];
        if s1 == topo.face_edge_signs[f2][k2] {
            return flat;
        }
        // Face 1 traverses the edge tail → head when its sign is +1.
        let along = if s1 > 0 { edge } else { -edge };
        let [sin, cos] = triangle::turning_sin_cos(
            DVec3::from_array(normals[f1]),
            DVec3::from_array(normals[f2]),
            along,
            sqrt_l2,
        );
        [sin, cos, length]
    }
}

/// How face normals are averaged into vertex normals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VertexNormalWeighting {
    /// Each incident face counts once.
    Uniform,
    /// Weighted by face area (the sum of area vectors).
    Area,
    /// Weighted by the corner angle at the vertex (Thürmer & Wüthrich).
    Angle,
}

/// Unit vertex normals averaged from the face normals with the given weighting.
///
/// Zero at unreferenced vertices and where the weighted sum vanishes. (The area-gradient normal
/// is [`crate::curvature::area_gradient_normals`].)
pub fn vertex_normals(mesh: &TriMesh, weighting: VertexNormalWeighting) -> Vec<DVec3> {
    let acc = super::scatter::scatter_corners(mesh.n_vertices(), &mesh.triangles, |f| {
        let p = mesh.corners(f);
        let av = triangle::area_vector(&p);
        match weighting {
            VertexNormalWeighting::Uniform => [triangle::normalize_or_zero(av); 3],
            VertexNormalWeighting::Area => [av; 3],
            VertexNormalWeighting::Angle => {
                let n = triangle::normalize_or_zero(av);
                triangle::corner_angles(&p).map(|th| th * n)
            }
        }
    });
    acc.into_par_iter()
        .map(triangle::normalize_or_zero)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin::Builtin;

    /// The sums taken in the table's pass are those of separate passes: the x's bit for bit
    /// `sum_blocked`'s, the counts exact, on any number of threads, with a partial last block.
    #[test]
    fn cotangent_table_with_sums_as_sum_blocked() {
        for spec in ["torus:120x60", "icosphere:4", "cylinder:61x29"] {
            let mesh = Builtin::parse(spec).unwrap().unwrap().mesh();
            let areas = FaceAreas::new(&mesh, crate::geometry::DegeneratePolicy::Error).unwrap();
            let x = |f: usize| {
                let [a, b, c] = mesh.corners(f);
                a.dot(b.cross(c)) + 1e-3 * f as f64
            };
            let want = super::super::scatter::sum_blocked(mesh.n_faces(), x);
            let obtuse = (0..mesh.n_faces())
                .filter(|&f| areas.cotangents(&mesh, f).iter().any(|&c| c < 0.0))
                .count();
            for t in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .unwrap();
                let (table, sum, count) = pool.install(|| {
                    areas.cotangent_table_with(&mesh, |f, p, cot| {
                        assert_eq!(*p, mesh.corners(f));
                        (x(f), cot.iter().any(|&c| c < 0.0) as usize)
                    })
                });
                assert_eq!(table, areas.cotangent_table(&mesh), "{spec}");
                assert_eq!(sum.to_bits(), want.to_bits(), "{spec}, {t} threads");
                assert_eq!(count, obtuse, "{spec}, {t} threads");
            }
            assert!(
                mesh.n_faces() % super::super::scatter::SUM_BLOCK != 0 || spec != "cylinder:61x29"
            );
        }
    }

    /// The turning angles taken four edges at a time are, edge by edge, the scalar formula
    /// [`triangle::turning_angle`] on the edge's two faces (0 on boundary edges), to the bit:
    /// on builtins with a boundary and without, and on edge counts that leave a partial group.
    #[test]
    fn turning_angles_in_lanes_are_the_scalar_formula() {
        for spec in ["torus:13x7", "cylinder:9x5", "icosphere:2"] {
            let mesh = Builtin::parse(spec).unwrap().unwrap().mesh();
            let topo = Topology::new(&mesh);
            let got = turning_angles(&mesh, &topo);
            assert_eq!(got.len(), topo.n_edges());
            for (e, &psi) in got.iter().enumerate() {
                let want = match topo.edge_half_edges(e) {
                    &[h1, h2] => {
                        let (f1, f2) = ((h1 / 3) as usize, (h2 / 3) as usize);
                        let [a, b] = topo.edges[e];
                        let edge = mesh.positions[b as usize] - mesh.positions[a as usize];
                        let along = if topo.face_edge_signs[f1][(h1 % 3) as usize] > 0 {
                            edge
                        } else {
                            -edge
                        };
                        let n = |f: usize| triangle::unit_normal(&mesh.corners(f));
                        triangle::turning_angle(n(f1), n(f2), along)
                    }
                    _ => 0.0,
                };
                assert_eq!(psi.to_bits(), want.to_bits(), "{spec}, edge {e}");
            }
        }
        let sizes: Vec<usize> = ["torus:13x7", "cylinder:9x5", "icosphere:2"]
            .iter()
            .map(|s| Topology::new(&Builtin::parse(s).unwrap().unwrap().mesh()).n_edges() % 4)
            .collect();
        assert!(sizes.iter().any(|&r| r != 0), "no partial group: {sizes:?}");
    }

    /// Two consistently oriented faces folded onto each other turn by exactly π (the fold rule
    /// of [`triangle::turning_angle`]), also as one lane of a group of edges.
    #[test]
    fn a_folded_edge_turns_by_pi() {
        // The fourth corner a little above and a little below the plane: sin ψ is ±1e-14, so
        // that without the rule the angle would be +π or −π as rounding decides.
        for lift in [1e-14, -1e-14] {
            let positions = vec![
                DVec3::new(0.0, 0.0, 0.0),
                DVec3::new(1.0, 0.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                DVec3::new(0.5, 1.0, lift),
            ];
            let mesh = TriMesh::new(positions, vec![[0, 1, 2], [1, 0, 3]]).unwrap();
            let topo = Topology::new(&mesh);
            let psi = turning_angles(&mesh, &topo);
            let shared = (0..topo.n_edges())
                .find(|&e| topo.edges[e] == [0, 1])
                .unwrap();
            for (e, &p) in psi.iter().enumerate() {
                let want = if e == shared {
                    std::f64::consts::PI
                } else {
                    0.0
                };
                assert_eq!(p.to_bits(), want.to_bits(), "lift {lift}, edge {e}");
            }
        }
    }

    /// The streamed sum is bit for bit the sum of the stored per-edge values (the curvature job
    /// relies on it for the total mean curvature), on any number of threads.
    #[test]
    fn sum_edge_turning_is_the_sum_of_per_edge_turning() {
        for spec in ["torus:120x60", "cylinder:60x30", "icosphere:4"] {
            let mesh = Builtin::parse(spec).unwrap().unwrap().mesh();
            let topo = Topology::new(&mesh);
            let f = |psi: f64, len: f64| 0.5 * psi * len;
            let stored = per_edge_turning(&mesh, &topo, f);
            let want = super::super::scatter::sum_blocked(stored.len(), |e| stored[e]);
            for t in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .unwrap();
                let got = pool.install(|| {
                    let scratch = vec![[7.0; 3]; mesh.n_faces()];
                    sum_edge_turning(&mesh, &topo, None, scratch, |_, p, l| f(p, l))
                });
                assert_eq!(got.to_bits(), want.to_bits(), "{spec}, {t} threads");
            }
        }
    }
}
