//! `pour mesh`: surface reconstruction of particle files (PLY, legacy VTK, VTU, BGEO,
//! XYZ, JSON: what splashsurf reads) into VTU/PLY/OBJ meshes.

use anyhow::{Context, bail};
use pour_sph::io::mesh_io::write_mesh;
use pour_sph::io::points_in::{POINT_EXTENSIONS, read_points};
use pour_sph::surface::{SurfaceParams, reconstruct_surface};
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of `pour mesh`.
#[derive(clap::Args, Debug, Clone)]
pub struct MeshArgs {
    /// A particle file (PLY, legacy VTK, VTU, BGEO, XYZ or JSON), or a folder of them
    /// (frames).
    pub input: PathBuf,
    /// Output: a mesh file (`.vtu`, `.ply` or `.obj`) for one input file, or a folder
    /// (a name without an extension), which receives `NAME.EXT` per input file in each
    /// of `--formats`. Never the input itself or the input's folder.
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
    #[arg(long, value_delimiter = ',', default_value = "vtu,ply")]
    pub formats: Vec<MeshFormat>,
}

/// A mesh file format.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeshFormat {
    /// VTK XML unstructured grid.
    Vtu,
    /// Wavefront OBJ (z up).
    Obj,
    /// Binary little-endian PLY.
    Ply,
}

impl MeshFormat {
    fn extension(self) -> &'static str {
        match self {
            MeshFormat::Vtu => "vtu",
            MeshFormat::Obj => "obj",
            MeshFormat::Ply => "ply",
        }
    }
}

/// `path` made absolute with its folder resolved (the file itself need not exist), to
/// compare an output with an input.
fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty());
    let base = parent
        .map(|p| p.canonicalize().unwrap_or_else(|_| p.to_path_buf()))
        .unwrap_or_else(|| std::env::current_dir().unwrap_or_default());
    match path.file_name() {
        Some(name) => base.join(name),
        None => base,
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
            bail!(
                "{}: no particle files ({})",
                args.input.display(),
                POINT_EXTENSIONS.map(|e| format!(".{e}")).join(", ")
            );
        }
        if resolved(&args.output) == resolved(&args.input) {
            bail!(
                "--out {}: is the input folder; the meshes would replace the particle files (choose another folder)",
                args.output.display()
            );
        }
        let mesh_name = args
            .output
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .is_some_and(|e| ["obj", "ply", "vtu"].contains(&e.as_str()));
        if args.output.is_file() || mesh_name {
            bail!(
                "--out {}: is a file name; a folder of frames needs an output folder",
                args.output.display()
            );
        }
        // Every input is read before anything is written, so that a damaged frame
        // leaves no meshes of the others behind.
        frames
            .par_iter()
            .map(|frame| read_points(frame).map(|_| ()))
            .collect::<pour_sph::Result<Vec<()>>>()?;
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
    if resolved(&args.output) == resolved(&args.input) {
        bail!(
            "--out {}: is the input file; choose another name",
            args.output.display()
        );
    }
    match ext.as_deref() {
        Some("obj" | "ply" | "vtu") => mesh_file(&args.input, &args.output, &params),
        Some(other) => bail!(
            "--out {}: unknown extension `.{other}`: a mesh file ends in .vtu, .ply or .obj, and an output folder has no extension",
            args.output.display()
        ),
        None => {
            if args.output.is_file() {
                bail!("--out {}: is a file, not a folder", args.output.display());
            }
            // Read first: a bad input leaves no empty folder behind.
            read_points(&args.input)?;
            std::fs::create_dir_all(&args.output)
                .with_context(|| format!("cannot create {}", args.output.display()))?;
            mesh_into_folder(&args.input, &args.output, &args.formats, &params)
        }
    }
}

/// The particle files directly in `dir` (by extension), sorted by name, one per name: a
/// run's `particles/` holds each frame as `.ply` and `.vtu` (and `.bgeo`), which would
/// all be meshed to the same outputs; the first of PLY, VTU, BGEO, then the others in
/// [`POINT_EXTENSIONS`]' order is taken.
fn particle_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = all_particle_files(dir)?;
    let rank = |p: &PathBuf| {
        let ext = p
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase())
            .unwrap_or_default();
        ["ply", "vtu", "bgeo"]
            .iter()
            .chain(POINT_EXTENSIONS.iter())
            .position(|&e| e == ext)
            .unwrap_or(usize::MAX)
    };
    files.sort_by(|a, b| (a.file_stem(), rank(a)).cmp(&(b.file_stem(), rank(b))));
    files.dedup_by(|later, first| later.file_stem() == first.file_stem());
    Ok(files)
}

/// Every particle file directly in `dir` (by extension), sorted by name.
fn all_particle_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot list {}", dir.display()))? {
        let path = entry
            .with_context(|| format!("cannot list {}", dir.display()))?
            .path();
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        if path.is_file()
            && ext
                .as_deref()
                .is_some_and(|e| POINT_EXTENSIONS.contains(&e))
        {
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
    let stem = input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "mesh".to_owned());
    let targets: Vec<PathBuf> = formats
        .iter()
        .map(|f| folder.join(format!("{stem}.{}", f.extension())))
        .collect();
    // Checked before anything is written, so a refusal leaves no file behind.
    if targets.iter().any(|t| resolved(t) == resolved(input)) {
        bail!(
            "{}: the mesh would replace this input file; choose another output folder or format",
            input.display()
        );
    }
    let positions = read_points(input)?;
    let mesh = reconstruct_surface(&positions, params, None)
        .with_context(|| format!("reconstructing {}", input.display()))?;
    for target in &targets {
        write_mesh(target, &mesh)?;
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
            formats: vec![MeshFormat::Obj, MeshFormat::Ply, MeshFormat::Vtu],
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

    /// Found in review: a damaged frame left the meshes of the others behind, a bad
    /// single input an empty folder, `--out b.ply` for a folder made a folder named
    /// `b.ply`, and a run's frames in two formats were meshed twice to the same names.
    #[test]
    fn a_bad_frame_leaves_nothing_and_a_frame_in_two_formats_is_meshed_once() {
        let dir = tempfile::tempdir().expect("tempdir");
        let frames = dir.path().join("frames");
        std::fs::create_dir(&frames).expect("mkdir");
        for k in 0..3 {
            write_frame(&frames.join(format!("frame_{k:05}.ply")), &blob());
        }
        let good = std::fs::read(frames.join("frame_00000.ply")).expect("read");
        std::fs::write(frames.join("frame_00003.ply"), &good[..good.len() / 2]).expect("write");
        let out = dir.path().join("meshes");
        let err = run(&args(frames.clone(), out.clone())).expect_err("a truncated frame");
        assert!(format!("{err:#}").contains("frame_00003.ply"), "{err:#}");
        assert!(!out.exists(), "meshes written before the error");
        std::fs::remove_file(frames.join("frame_00003.ply")).expect("remove");
        let err = run(&args(frames.clone(), dir.path().join("b.ply"))).expect_err("a file name");
        assert!(format!("{err:#}").contains("b.ply"), "{err:#}");
        assert!(!dir.path().join("b.ply").exists());
        let bad = dir.path().join("bad.ply");
        std::fs::write(
            &bad,
            b"ply\nformat ascii 1.0\nelement vertex 1\nend_header\n",
        )
        .expect("write");
        assert!(run(&args(bad, dir.path().join("nd"))).is_err());
        assert!(!dir.path().join("nd").exists(), "an empty folder was left");
        // The same frames also as XYZ text: each frame is meshed once, from its PLY.
        for k in 0..3 {
            let text: String = blob()
                .iter()
                .map(|p| format!("{} {} {}\n", p[0] + 1.0, p[1], p[2]))
                .collect();
            std::fs::write(frames.join(format!("frame_{k:05}.xyz")), text).expect("write");
        }
        let picked = particle_files(&frames).expect("list");
        assert_eq!(picked.len(), 3, "{picked:?}");
        assert!(
            picked
                .iter()
                .all(|p| p.extension().is_some_and(|e| e == "ply"))
        );
    }

    /// A 4×4×4 lattice of particles 0.025 m apart.
    fn blob() -> Vec<[f32; 3]> {
        let mut blob = Vec::new();
        for k in 0..4 {
            for j in 0..4 {
                for i in 0..4 {
                    blob.push([i as f32 * 0.025, j as f32 * 0.025, k as f32 * 0.025]);
                }
            }
        }
        blob
    }

    #[test]
    fn reads_what_splashsurf_reads_and_gives_the_same_mesh() {
        use pour_sph::io::{bgeo, vtu};
        use pour_sph::math::Vec3;
        let dir = tempfile::tempdir().expect("tempdir");
        let points: Vec<Vec3> = blob().iter().map(|p| Vec3::from_array(*p)).collect();
        write_frame(&dir.path().join("a.ply"), &blob());
        let mut vtu_bytes = Vec::new();
        vtu::write_vtu(&mut vtu_bytes, &points, &[], vtu::Cells::Vertices, None).expect("vtu");
        std::fs::write(dir.path().join("a.vtu"), vtu_bytes).expect("write");
        let mut bgeo_bytes = Vec::new();
        bgeo::write_bgeo(&mut bgeo_bytes, &points, &[]).expect("bgeo");
        std::fs::write(dir.path().join("a.bgeo"), bgeo_bytes).expect("write");
        let xyz: Vec<u8> = blob()
            .iter()
            .flat_map(|p| p.iter().flat_map(|c| c.to_le_bytes()))
            .collect();
        std::fs::write(dir.path().join("a.xyz"), xyz).expect("write");
        let json = serde_json::to_string(&blob()).expect("json");
        std::fs::write(dir.path().join("a.json"), json).expect("write");
        let mut meshes = Vec::new();
        for ext in ["ply", "vtu", "bgeo", "xyz", "json"] {
            let out = dir.path().join(format!("mesh_{ext}.obj"));
            run(&args(dir.path().join(format!("a.{ext}")), out.clone())).expect(ext);
            meshes.push(std::fs::read_to_string(out).expect("read"));
        }
        assert!(meshes[0].lines().any(|l| l.starts_with("f ")));
        assert!(
            meshes.iter().all(|m| *m == meshes[0]),
            "the formats disagree"
        );
    }

    #[test]
    fn refuses_unknown_extensions_and_writing_over_its_input() {
        let dir = tempfile::tempdir().expect("tempdir");
        let frames = dir.path().join("frames");
        std::fs::create_dir(&frames).expect("mkdir");
        let input = frames.join("frame_00000.ply");
        write_frame(&input, &blob());
        let before = std::fs::read(&input).expect("read");
        let stl = dir.path().join("mesh.stl");
        let e = format!(
            "{:#}",
            run(&args(input.clone(), stl.clone())).expect_err("stl")
        );
        assert!(e.contains(".stl") && e.contains(".vtu"), "{e}");
        assert!(!stl.exists(), "a folder named mesh.stl was made");
        for out in [
            input.clone(),
            frames.clone(),
            frames.join("."),
            frames.clone().join("..").join("frames"),
        ] {
            let source = if out.is_dir() {
                frames.clone()
            } else {
                input.clone()
            };
            let e = format!("{:#}", run(&args(source, out.clone())).expect_err("self"));
            assert!(e.contains("input"), "{}: {e}", out.display());
        }
        // One file into its own folder: the .ply mesh would replace it.
        let mut one = args(input.clone(), frames.clone());
        one.formats = vec![MeshFormat::Ply];
        assert!(run(&one).is_err());
        one.formats = vec![MeshFormat::Obj, MeshFormat::Ply];
        assert!(run(&one).is_err());
        assert!(
            !frames.join("frame_00000.obj").exists(),
            "half an output was written"
        );
        assert_eq!(
            std::fs::read(&input).expect("read"),
            before,
            "the input was changed"
        );
    }
}
