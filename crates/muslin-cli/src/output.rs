//! What a run leaves in its output folder (docs/cli.md, "Outputs"): the cloth
//! as OBJ (a group per piece) and PLY, the objects as the simulation saw them,
//! report.json, and optionally frames. Every file is written atomically.

use crate::error::CliError;
use muslin_core::sim::RunReport;
use muslin_core::{Simulation, TriMesh};
use muslin_formats::scenes::BuiltScene;
use muslin_formats::{write_atomic_bytes, write_obj, write_ply, FormatError, ImportReport};
use serde::Serialize;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Creates the output folder (and its `frames/` when frames are saved).
pub fn prepare_dir(dir: &Path, frames: bool) -> Result<(), CliError> {
    let target = if frames {
        dir.join("frames")
    } else {
        dir.to_path_buf()
    };
    std::fs::create_dir_all(&target).map_err(|e| {
        let code = if dir.is_file() {
            crate::error::exit::BAD_INPUT
        } else {
            crate::error::exit::FAILURE
        };
        CliError {
            message: format!("cannot create the output folder {}: {e}", target.display()),
            code,
        }
    })
}

/// An OBJ group name: no whitespace (write_obj refuses it).
fn group_name(name: &str) -> String {
    let cleaned: String = name
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    if cleaned.is_empty() {
        "unnamed".into()
    } else {
        cleaned
    }
}

/// One saved frame, as listed in frames/index.json.
#[derive(Serialize)]
struct Frame {
    file: String,
    step: u64,
    /// Simulated time [s].
    time_s: f64,
}

/// Saves every `every`-th step as `frames/frame_<step>.ply`. Called from the
/// run's progress callback, so it keeps its first error for the end.
pub struct FrameWriter {
    dir: PathBuf,
    every: u64,
    frames: Vec<Frame>,
    error: Option<FormatError>,
}

impl FrameWriter {
    pub fn new(dir: &Path, every: u64) -> FrameWriter {
        FrameWriter {
            dir: dir.to_path_buf(),
            every,
            frames: Vec::new(),
            error: None,
        }
    }

    /// The frames saved so far: (file, step, time [s]), for a checkpoint.
    pub fn saved(&self) -> Vec<(String, u64, f64)> {
        self.frames
            .iter()
            .map(|f| (f.file.clone(), f.step, f.time_s))
            .collect()
    }

    /// Continues a resumed run's frame list.
    pub fn restore(&mut self, frames: Vec<(String, u64, f64)>) {
        self.frames = frames
            .into_iter()
            .map(|(file, step, time_s)| Frame { file, step, time_s })
            .collect();
    }

    pub fn after_step(&mut self, sim: &Simulation) {
        let step = sim.state.step;
        if self.every == 0 || step % self.every != 0 || self.error.is_some() {
            return;
        }
        let file = format!("frames/frame_{step:06}.ply");
        match write_ply(
            &self.dir.join(&file),
            &sim.state.positions,
            &sim.model.triangles,
        ) {
            Ok(()) => self.frames.push(Frame {
                file,
                step,
                time_s: sim.state.time,
            }),
            Err(e) => self.error = Some(e),
        }
    }

    /// Writes frames/index.json; returns the files written (relative to the
    /// output folder).
    fn finish(self) -> Result<Vec<String>, CliError> {
        if let Some(e) = self.error {
            return Err(CliError::output(e));
        }
        if self.every == 0 {
            return Ok(Vec::new());
        }
        #[derive(Serialize)]
        struct Index<'a> {
            every: u64,
            frames: &'a [Frame],
        }
        let json = serde_json::to_vec_pretty(&Index {
            every: self.every,
            frames: &self.frames,
        })
        .map_err(|e| CliError::failure(format!("frames/index.json: {e}")))?;
        write_atomic_bytes(&self.dir.join("frames/index.json"), &json).map_err(CliError::output)?;
        let mut files: Vec<String> = self.frames.into_iter().map(|f| f.file).collect();
        files.push("frames/index.json".into());
        Ok(files)
    }
}

/// report.json: every field of [`RunReport`] at the top level, plus where
/// the run came from and what it wrote. Keys are a promise to scripts: add,
/// never rename.
#[derive(Serialize)]
struct ReportFile<'a> {
    scene: &'a str,
    muslin_version: &'static str,
    /// Worker threads of the run (rayon's pool).
    threads: usize,
    #[serde(flatten)]
    run: &'a RunReport,
    /// Object name → what reading its file found and repaired (objects read
    /// from files only).
    imports: BTreeMap<&'a str, &'a ImportReport>,
    /// Files written, relative to the output folder, report.json last.
    outputs: &'a [String],
}

/// Writes cloth.obj, cloth.ply, object.obj (when there are objects), the
/// frame index and report.json; returns the report and the files written.
pub fn write_results(
    dir: &Path,
    scene: &BuiltScene,
    sim: &Simulation,
    frames: FrameWriter,
) -> Result<(RunReport, Vec<String>), CliError> {
    let model = &sim.model;
    let positions = &sim.state.positions;
    let mut outputs = Vec::new();

    let groups: Vec<(String, Range<usize>)> = model
        .pieces
        .iter()
        .map(|p| (group_name(&p.name), p.triangles.clone()))
        .collect();
    write_obj(&dir.join("cloth.obj"), positions, &model.triangles, &groups)
        .map_err(CliError::output)?;
    outputs.push("cloth.obj".to_string());
    write_ply(&dir.join("cloth.ply"), positions, &model.triangles).map_err(CliError::output)?;
    outputs.push("cloth.ply".to_string());

    if !scene.builder.objects.is_empty() {
        let mut all = TriMesh::default();
        let mut groups = Vec::new();
        for (name, mesh) in &scene.builder.objects {
            let start = all.triangles.len();
            all.append(mesh);
            groups.push((group_name(name), start..all.triangles.len()));
        }
        write_obj(
            &dir.join("object.obj"),
            &all.positions,
            &all.triangles,
            &groups,
        )
        .map_err(CliError::output)?;
        outputs.push("object.obj".to_string());
    }

    outputs.extend(frames.finish()?);
    outputs.push("report.json".to_string());

    let report = sim.report();
    let file = ReportFile {
        scene: &scene.name,
        muslin_version: env!("CARGO_PKG_VERSION"),
        threads: rayon::current_num_threads(),
        run: &report,
        imports: scene
            .imports
            .iter()
            .map(|(name, r)| (name.as_str(), r))
            .collect(),
        outputs: &outputs,
    };
    let mut json = serde_json::to_vec_pretty(&file)
        .map_err(|e| CliError::failure(format!("report.json: {e}")))?;
    json.push(b'\n');
    write_atomic_bytes(&dir.join("report.json"), &json).map_err(CliError::output)?;
    // The viewer page and preview.png, from the files above (docs/viewer.md).
    crate::render::write_run_views(dir, scene, sim)?;
    Ok((report, outputs))
}
