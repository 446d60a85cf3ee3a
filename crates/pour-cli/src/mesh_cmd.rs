//! `pour mesh`: surface reconstruction of particle files into OBJ/PLY meshes.

use anyhow::{Context, bail};
use pour_sph::io::mesh_io::write_mesh;
use pour_sph::io::points_in::read_points;
use pour_sph::surface::{SurfaceParams, reconstruct_surface};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `pour mesh`.
#[derive(clap::Args, Debug, Clone)]
pub struct MeshArgs {
    /// A particle file (PLY or legacy VTK), or a folder of them (frames).
    pub input: PathBuf,
    /// Output: a mesh file (`.obj` or `.ply`) for one input file, or a folder, which
    /// receives `NAME.obj` and/or `NAME.ply` per input file (see `--formats`).
    #[arg(long = "out", short = 'o', value_name = "OUTPUT")]
    pub output: PathBuf,
    /// Particle radius (m): half the particle spacing.
    #[arg(long, value_name = "M")]
    pub radius: f32,
    /// Marching-cubes cell size (m) [default: the particle radius].
    #[arg(long, value_name = "M")]
    pub cell: Option<f32>,
    /// Iso value of the colour field (0 < iso < 1) [default: 0.65].
    #[arg(long)]
    pub iso: Option<f32>,
    /// Kernel support radius (m) [default: 4 × the particle radius].
    #[arg(long, value_name = "M")]
    pub support: Option<f32>,
    /// Mesh formats written into an output folder.
    #[arg(long, value_delimiter = ',', default_value = "obj,ply")]
    pub formats: Vec<MeshFormat>,
}

/// A mesh file format.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// Wavefront OBJ.
    Obj,
    /// Binary little-endian PLY.
    Ply,
}

impl MeshFormat {
    fn extension(self) -> &'static str {
        match self {
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
        }
    }
}

impl MeshArgs {
    /// The reconstruction parameters these options ask for.
    pub fn params(&self) -> anyhow::Result<SurfaceParams> {
        let mut params = SurfaceParams::new(self.radius);
        if let Some(cell) = self.cell {
            params.cell_size_m = cell;
        }
        if let Some(iso) = self.iso {
            params.iso_value = iso;
        }
        if let Some(support) = self.support {
            params.support_radius_m = support;
        }
        params
            .validate()
            .context("invalid --radius/--cell/--iso/--support")?;
        Ok(params)
    }
}

/// Runs `pour mesh`: one file to one mesh (or to a folder), or a folder of frames, in
/// parallel, to a folder. A frame without particles gives an empty mesh.
pub fn run(args: &MeshArgs) -> anyhow::Result<()> {
    let params = args.params()?;
    if args.formats.is_empty() {
        bail!("--formats lists no format");
    }
    if args.input.is_dir() {
        let frames = particle_files(&args.input)?;
        if frames.is_empty() {
            bail!("{}: no .ply or .vtk files", args.input.display());
        }
        std::fs::create_dir_all(&args.output)
            .with_context(|| format!("cannot create {}", args.output.display()))?;
        frames
            .par_iter()
            .map(|frame| mesh_into_folder(frame, &args.output, &args.formats, &params))
            .collect::<anyhow::Result<Vec<()>>>()?;
        return Ok(());
    }
    let ext = args
        .output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match ext.as_deref() {
        Some("obj" | "ply") => mesh_file(&args.input, &args.output, &params),
        _ => {
            std::fs::create_dir_all(&args.output)
                .with_context(|| format!("cannot create {}", args.output.display()))?;
            mesh_into_folder(&args.input, &args.output, &args.formats, &params)
        }
    }
}

/// The `.ply` and `.vtk` files directly in `dir`, sorted by name.
fn particle_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let path = entry
            .with_context(|| format!("cannot list {}", dir.display()))?
            .path();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if path.is_file() && matches!(ext.as_deref(), Some("ply" | "vtk")) {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

fn mesh_file(input: &Path, output: &Path, params: &SurfaceParams) -> anyhow::Result<()> {
    let positions = read_points(input)?;
    let mesh = reconstruct_surface(&positions, params, None)
        .with_context(|| format!("reconstructing {}", input.display()))?;
    write_mesh(output, &mesh)?;
    Ok(())
}

fn mesh_into_folder(
    input: &Path,
    folder: &Path,
    formats: &[MeshFormat],
    params: &SurfaceParams,
) -> anyhow::Result<()> {
    let positions = read_points(input)?;
    let mesh = reconstruct_surface(&positions, params, None)
        .with_context(|| format!("reconstructing {}", input.display()))?;
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".to_owned());
    for format in formats {
        write_mesh(
            &folder.join(format!("{stem}.{}", format.extension())),
            &mesh,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// Writes a particle frame in our format: binary PLY with x y z vx vy vz density
    /// pressure.
    fn write_frame(path: &Path, points: &[[f32; 3]]) {
        let mut f = std::fs::File::create(path).expect("create");
        write!(
            f,
            "ply\nformat binary_little_endian 1.0\nelement vertex {}\n\
             property float x\nproperty float y\nproperty float z\nproperty float vx\n\
             property float vy\nproperty float vz\nproperty float density\n\
             property float pressure\nend_header\n",
            points.len()
        )
        .expect("write");
        for p in points {
            for v in [p[0], p[1], p[2], 0.0, 0.0, 0.0, 1000.0, 0.0] {
                f.write_all(&v.to_le_bytes()).expect("write");
            }
        }
    }

    fn args(input: PathBuf, output: PathBuf) -> MeshArgs {
        MeshArgs {
            input,
            output,
            radius: 0.0125,
            cell: None,
            iso: None,
            support: None,
            formats: vec![MeshFormat::Obj, MeshFormat::Ply],
        }
    }

    #[test]
    fn meshes_a_folder_of_frames_including_an_empty_one() {
        let dir = tempfile::tempdir().expect("tempdir");
        let frames = dir.path().join("frames");
        std::fs::create_dir(&frames).expect("mkdir");
        let mut blob = Vec::new();
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    blob.push([i as f32 * 0.025, j as f32 * 0.025, k as f32 * 0.025]);
                }
            }
        }
        write_frame(&frames.join("frame_00000.ply"), &blob);
        write_frame(&frames.join("frame_00001.ply"), &[]);
        let out = dir.path().join("surface");
        run(&args(frames, out.clone())).expect("mesh");
        for name in ["frame_00000", "frame_00001"] {
            for ext in ["obj", "ply"] {
                assert!(out.join(format!("{name}.{ext}")).is_file(), "{name}.{ext}");
            }
        }
        let obj = std::fs::read_to_string(out.join("frame_00000.obj")).expect("read");
        assert!(obj.lines().any(|l| l.starts_with("f ")));
        let empty = std::fs::read_to_string(out.join("frame_00001.obj")).expect("read");
        assert!(!empty.lines().any(|l| l.starts_with("f ")));
    }

    #[test]
    fn one_file_to_one_mesh_and_bad_input_is_an_error() {
        let dir = tempfile::tempdir().expect("tempdir");
        let input = dir.path().join("p.ply");
        write_frame(&input, &[[0.0, 0.0, 0.0]]);
        let out = dir.path().join("blob.ply");
        run(&args(input, out.clone())).expect("mesh");
        assert!(out.is_file());
        let bad = dir.path().join("bad.ply");
        std::fs::write(
            &bad,
            b"ply\nformat ascii 1.0\nelement vertex 1\nend_header\n",
        )
        .expect("write");
        let err = run(&args(bad, dir.path().join("x.obj"))).expect_err("must fail");
        assert!(format!("{err:#}").contains("bad.ply"), "{err:#}");
    }
}
