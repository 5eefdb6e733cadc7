//! `hodge info MESH [--json]`.

use hodge::report::MeshReport;
use hodge::topology::Topology;

/// Arguments of `hodge info`.
#[derive(clap::Args)]
pub struct Args {
    /// Mesh file or built-in surface (see `hodge --help`).
    pub mesh: String,
    #[command(flatten)]
    pub json: crate::report::JsonArg,
}

pub fn run(args: Args) -> hodge::Result<()> {
    let summary = crate::report::Summary::start("info");
    // A spinner on a terminal (hidden when piped) while the mesh is read and analysed.
    let bar = crate::report::Bar::new(0, "");
    bar.bar().set_message(format!("reading {}", args.mesh));
    let loaded = hodge::io::load(&args.mesh)?;
    bar.bar().set_message("topology");
    let topo = Topology::new(&loaded.mesh);
    let r = MeshReport::new(&loaded, &topo)?;
    drop(bar);
    if args.json.json {
        crate::report::print_stdout(&(crate::report::envelope(&loaded.source, &r) + "\n"))?;
        summary.finish();
        return Ok(());
    }
    let yn = |b: bool| if b { "yes" } else { "no" };
    println!("mesh            {}", loaded.source);
    println!(
        "vertices        {} ({} unreferenced)",
        r.vertices, r.unreferenced_vertices
    );
    println!(
        "faces           {} triangles ({} polygons split)",
        r.faces, r.polygons_split
    );
    println!("edges           {}", r.edges);
    println!("euler char.     {}", r.euler_characteristic);
    println!("components      {}", r.components);
    match r.genus {
        Some(g) => println!("genus           {g}"),
        None => println!("genus           - (not one closed orientable manifold component)"),
    }
    println!(
        "boundary        {} edges in {} loops",
        r.boundary_edges, r.boundary_loops
    );
    println!(
        "closed {}   manifold {}   oriented {}",
        yn(r.closed),
        yn(r.manifold),
        yn(r.oriented)
    );
    println!("area            {:.6e}", r.area);
    let [lo, hi] = r.bounding_box;
    println!(
        "bounding box    [{:.4}, {:.4}, {:.4}] .. [{:.4}, {:.4}, {:.4}]",
        lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
    );
    // The intrinsic Delaunay triangulation's flips (issue 18); not defined with zero-area faces.
    match r.intrinsic_delaunay_flips {
        Some(n) => println!("intrinsic Delaunay  {n} edge flips"),
        None => println!("intrinsic Delaunay  - (not defined: the mesh has zero-area faces)"),
    }
    let problems = [
        ("non-manifold edges", r.non_manifold_edges),
        ("non-manifold vertices", r.non_manifold_vertices),
        ("inconsistently oriented edges", r.inconsistent_edges),
        ("unreferenced vertices", r.unreferenced_vertices),
        ("degenerate faces", r.degenerate_faces),
        ("duplicate faces", r.duplicate_faces),
    ];
    let found: Vec<_> = problems.iter().filter(|p| p.1 > 0).collect();
    if found.is_empty() {
        println!("problems        none");
    } else {
        println!("problems");
        for (name, n) in found {
            println!("  {n:>8}  {name}");
        }
    }
    summary.finish();
    Ok(())
}
