//! What every fuzz target checks (shared by `#[path]`).
#![allow(dead_code)]

use hodge::io::{LoadedMesh, obj, off, ply, stl};
use std::path::Path;

/// A reader.
#[derive(Clone, Copy)]
pub enum Format {
    Obj,
    Off,
    Ply,
    Stl,
}

impl Format {
    pub const ALL: [Format; 4] = [Format::Obj, Format::Off, Format::Ply, Format::Stl];

    fn name(self) -> &'static str {
        match self {
            Format::Obj => "fuzz.obj",
            Format::Off => "fuzz.off",
            Format::Ply => "fuzz.ply",
            Format::Stl => "fuzz.stl",
        }
    }
}

/// Parse `data` as `format`: no panic; an error is one line naming the file; a mesh has
/// faces, indices in range and finite positions.
pub fn read(format: Format, data: &[u8]) -> Option<LoadedMesh> {
    let path = Path::new(format.name());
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
            assert!(msg.starts_with(format.name()), "error without the file: {msg}");
            assert!(!msg.contains('\n'), "error of more than one line: {msg:?}");
            None
        }
    }
}
