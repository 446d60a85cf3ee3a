//! The particle-file readers (PLY, legacy VTK, VTU, BGEO plain or gzip, JSON, XYZ, and
//! our own frames): any bytes give points or an error, never a panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pour_sph::io::{bgeo, ply, points_in, vtu};

fuzz_target!(|data: &[u8]| {
    let _ = points_in::parse_points(data);
    let _ = points_in::parse_xyz(data);
    let _ = ply::parse_frame(data);
    let _ = vtu::parse_vtu(data);
    let _ = bgeo::parse_bgeo(data);
});
