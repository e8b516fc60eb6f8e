//! Mesh edit after `blockMesh`: parts of box sides (sub-patches such as the sheet pile's kb
//! and hl, SPEC §4.4) and internal no-flow baffles (SPEC §2.6), made with the mesh
//! utilities of Debian's OpenFOAM v1912:
//!
//! 1. `topoSet` builds a faceSet per part and per baffle, and a faceZone per baffle
//!    (`system/topoSetDict`);
//! 2. `createPatch -overwrite` moves each part's faces into a patch of its own and drops a
//!    side left without faces (`system/createPatchDict`);
//! 3. `createBaffles -overwrite` splits each baffle's faces into two wall patches
//!    `<name>_master` / `<name>_slave` (`system/createBafflesDict`).
//!
//! The dictionaries come from [`render::mesh_edit_dicts`]. None of the three renumbers
//! cells, so the cell order stays i + nx·(j + ny·k) (the backend's MESH check confirms it).
//! Afterwards the patch face counts in `constant/polyMesh/boundary` are checked against
//! [`FoamCase::expected_patches`] and the `0/` files are rendered again, now with the
//! conditions of the new patches. Each utility logs to `log.<utility>` in the case folder.
//!
//! Why baffles as wall patches: a wall (U = 0 fixed, ∂p/∂n = 0) carries no flux in the
//! porous PISO step (constrainHbyA sets HbyA = 0 there and the p equation has a
//! zero-gradient face), which is the no-flow baffle of SPEC §2.6; the native solver treats
//! its baffle sides the same way (U = 0, φ = 0, ∂p/∂n = 0).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use super::render::{self, FoamCase};
use super::{find_in_path, log_tail, OpenFoamPrograms, LOG_TAIL_LINES};
use crate::backends::BackendError;

/// An OpenFOAM utility next to `blockMesh`, else on `PATH`.
fn locate(programs: &OpenFoamPrograms, name: &str) -> Result<PathBuf, BackendError> {
    programs
        .block_mesh
        .parent()
        .map(|d| d.join(name))
        .filter(|p| p.is_file())
        .or_else(|| find_in_path(name))
        .ok_or_else(|| BackendError::Unavailable {
            program: name.to_string(),
            reason: "not next to blockMesh nor in PATH; install the Debian package openfoam".into(),
        })
}

/// Runs `utility -case <case_dir> [args]` with its output in `log.<utility>`.
pub(super) fn run_utility(
    programs: &OpenFoamPrograms,
    name: &str,
    args: &[&str],
    case_dir: &Path,
) -> Result<(), BackendError> {
    let program = locate(programs, name)?;
    let log_path = case_dir.join(format!("log.{name}"));
    let log = File::create(&log_path)?;
    let status = Command::new(&program)
        .arg("-case")
        .arg(case_dir)
        .args(args)
        .env("WM_PROJECT_DIR", &programs.wm_project_dir)
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .status()
        .map_err(|e| BackendError::Unavailable {
            program: program.display().to_string(),
            reason: e.to_string(),
        })?;
    if !status.success() {
        return Err(BackendError::ChildFailed {
            program: name.into(),
            reason: format!("exit status {status}"),
            last_lines: log_tail(&log_path, LOG_TAIL_LINES),
        });
    }
    Ok(())
}

/// Patch names and face counts of an OpenFOAM `boundary` file.
pub fn read_boundary(path: &Path) -> Result<Vec<(String, usize)>, BackendError> {
    let text = std::fs::read_to_string(path)?;
    let bad = |m: String| BackendError::Other(format!("{}: {m}", path.display()));
    // The list starts at the first `(` after the FoamFile header.
    let body = text
        .find("FoamFile")
        .and_then(|h| text[h..].find('}').map(|e| h + e + 1))
        .map(|s| &text[s..])
        .ok_or_else(|| bad("no FoamFile header".into()))?;
    let body = body
        .find('(')
        .map(|s| &body[s + 1..])
        .ok_or_else(|| bad("no patch list".into()))?;
    let mut out = Vec::new();
    let mut rest = body;
    while let Some(open) = rest.find('{') {
        let name = rest[..open]
            .split_whitespace()
            .last()
            .ok_or_else(|| bad("patch without a name".into()))?
            .to_string();
        let close = rest[open..]
            .find('}')
            .map(|c| open + c)
            .ok_or_else(|| bad(format!("patch {name} is not closed")))?;
        let entry = &rest[open + 1..close];
        let faces = entry
            .split(';')
            .find_map(|kv| {
                let mut t = kv.split_whitespace();
                (t.next() == Some("nFaces")).then(|| t.next().and_then(|v| v.parse().ok()))?
            })
            .ok_or_else(|| bad(format!("patch {name} has no nFaces")))?;
        out.push((name, faces));
        rest = &rest[close + 1..];
    }
    Ok(out)
}

/// Applies the parts and baffles of `case` to the blockMesh mesh in `case_dir` (nothing to
/// do without them).
pub fn apply(
    programs: &OpenFoamPrograms,
    case: &FoamCase,
    case_dir: &Path,
) -> Result<(), BackendError> {
    let dicts = render::mesh_edit_dicts(case).map_err(|e| BackendError::Other(e.to_string()))?;
    if dicts.is_empty() {
        return Ok(());
    }
    for (rel, text) in &dicts {
        std::fs::write(case_dir.join(rel), text)?;
    }
    let has = |rel: &str| dicts.iter().any(|(r, _)| r == rel);
    run_utility(programs, "topoSet", &[], case_dir)?;
    if has("system/createPatchDict") {
        run_utility(programs, "createPatch", &["-overwrite"], case_dir)?;
    }
    if has("system/createBafflesDict") {
        run_utility(programs, "createBaffles", &["-overwrite"], case_dir)?;
    }
    let boundary = case_dir.join("constant/polyMesh/boundary");
    let mut got = read_boundary(&boundary)?;
    let mut want = case.expected_patches();
    got.sort();
    want.sort();
    if got != want {
        return Err(BackendError::Other(format!(
            "the mesh edit gave the patches (name, faces) {got:?}, expected {want:?}; see the \
             log.topoSet, log.createPatch and log.createBaffles files in {}",
            case_dir.display()
        )));
    }
    render::render_box_fields(case, case_dir).map_err(|e| BackendError::Other(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_file_is_read() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("boundary");
        std::fs::write(
            &path,
            "FoamFile\n{\n    version 2.0;\n    class polyBoundaryMesh;\n}\n\n3\n(\n    xmin\n    {\n        \
             type wall;\n        inGroups 1(wall);\n        nFaces 6;\n        startFace 115;\n    }\n    \
             kb\n    {\n        type patch;\n        nFaces          12;\n        startFace 200;\n    }\n    \
             baffle0_master\n    {\n        type wall;\n        nFaces 0;\n        startFace 212;\n    }\n)\n",
        )
        .unwrap();
        let b = read_boundary(&path).unwrap();
        assert_eq!(
            b,
            vec![
                ("xmin".to_string(), 6),
                ("kb".to_string(), 12),
                ("baffle0_master".to_string(), 0)
            ]
        );
    }
}
