//! What every fuzz target checks (shared by `#[path]`).
#![allow(dead_code)]

use hodge::io::{LoadedMesh, obj, off, ply, stl};
use std::path::Path;

pub use hodge::io::Format;

/// The readers, in the order of the pipeline target's first byte (0 obj, 1 off, 2 ply, 3 stl).
pub const ALL: [Format; 4] = [Format::Obj, Format::Off, Format::Ply, Format::Stl];

/// The file name errors must start with.
fn name(format: Format) -> &'static str {
    match format {
        Format::Obj => "fuzz.obj",
        Format::Off => "fuzz.off",
        Format::Ply => "fuzz.ply",
        Format::Stl => "fuzz.stl",
    }
}

/// Parse `data` as `format`: no panic; an error is one line naming the file; a mesh has
/// faces, indices in range and finite positions.
pub fn read(format: Format, data: &[u8]) -> Option<LoadedMesh> {
    let path = Path::new(name(format));
    let got = match format {
        Format::Obj => obj::parse_obj(path, data),
        Format::Off => off::parse_off(path, data),
        Format::Ply => ply::parse_ply(path, data),
        Format::Stl => stl::parse_stl(path, data),
    };
    match got {
        Ok(m) => {
            let mesh = &m.mesh;
            assert!(mesh.n_faces() > 0, "a mesh without faces");
            let nv = mesh.n_vertices();
            for t in &mesh.triangles {
                assert!(t.iter().all(|&v| (v as usize) < nv), "index out of range {t:?}");
            }
            for p in &mesh.positions {
                assert!(p.is_finite(), "non-finite position {p:?}");
            }
            assert!(mesh.validate().is_ok());
            Some(m)
        }
        Err(e) => {
            let msg = e.to_string();
            assert!(msg.starts_with(name(format)), "error without the file: {msg}");
            assert!(!msg.contains('\n'), "error of more than one line: {msg:?}");
            None
        }
    }
}
