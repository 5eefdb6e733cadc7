//! Fuzz the STL reader on arbitrary bytes: no panic, and a mesh that comes out is valid
//! (faces, indices in range, finite positions); an error names the file.
#![no_main]

#[path = "common.rs"]
mod common;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    common::read(common::Format::Stl, data);
});
