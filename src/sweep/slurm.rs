//! `sweep --slurm`: the runs of a sweep as a Slurm job array. `DIR/tasks.txt` holds one
//! command line per run (the same `yadefoam run …` a local sweep starts, shell-quoted);
//! `DIR/sweep.slurm` is the array script: task k runs line k + 1 of `tasks.txt`, its output
//! in `DIR/runs/<k>.log`. Submit it with `sbatch DIR/sweep.slurm`; when the array is done,
//! `yadefoam sweep --collect DIR` writes `runs.csv` and the fit as a local sweep would. Any
//! task can be run by hand: `SLURM_ARRAY_TASK_ID=k bash DIR/sweep.slurm`. Every path in
//! both files is absolute and the tasks run in `DIR` (`#SBATCH --chdir`), so the array
//! runs the same wherever `sbatch` is started from.

use std::path::{Path, PathBuf};

use super::{plan, run_command, save, SweepOptions};

/// A word for the shell: in single quotes, each `'` written as `'\''`.
pub fn shell_quote(word: &str) -> String {
    format!("'{}'", word.replace('\'', r"'\''"))
}

/// Write `DIR/sweep.json`, `DIR/tasks.txt` and `DIR/sweep.slurm`; the script's path and
/// the number of tasks. A relative `DIR` is made absolute first (from the current folder).
pub fn write_array(o: &SweepOptions, program: &Path) -> Result<(PathBuf, usize), String> {
    let out = std::path::absolute(&o.out).map_err(|e| format!("{}: {e}", o.out.display()))?;
    let o = &SweepOptions { out, ..o.clone() };
    if o.search.is_some() {
        return Err(
            "--slurm runs a grid: a --search sweep chooses each value from the last \
                    one's outcomes"
                .into(),
        );
    }
    let runs = plan::plan(&o.param, o.repeats, &o.out)?;
    let io = |p: &Path| {
        let p = p.display().to_string();
        move |e: std::io::Error| format!("{p}: {e}")
    };
    std::fs::create_dir_all(o.out.join("runs")).map_err(io(&o.out))?;
    save(o)?;
    let tasks: Vec<String> = runs
        .iter()
        .map(|r| {
            run_command(o, r, program)
                .iter()
                .map(|w| shell_quote(w))
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect();
    let tasks_path = o.out.join("tasks.txt");
    std::fs::write(&tasks_path, tasks.join("\n") + "\n").map_err(io(&tasks_path))?;
    let script = format!(
        "#!/bin/bash\n\
         # yadefoam sweep of {key} over {values} values x {repeats} repeats: one array task\n\
         # per run. Submit: sbatch {script}; then: yadefoam sweep --collect {dir}\n\
         #SBATCH --job-name=yadefoam-sweep\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={dir}/runs/%5a.log\n\
         #SBATCH --chdir={dir}\n\
         set -euo pipefail\n\
         task=\"${{SLURM_ARRAY_TASK_ID:?set by Slurm, or by hand to run one task}}\"\n\
         line=$(sed -n \"$((task + 1))p\" {tasks})\n\
         if [ -z \"$line\" ]; then echo \"no task $task in {tasks}\" >&2; exit 2; fi\n\
         eval \"exec $line\"\n",
        key = o.param.key,
        values = o.param.values.len(),
        repeats = o.repeats,
        script = shell_quote(&o.out.join("sweep.slurm").display().to_string()),
        dir = o.out.display(),
        last = runs.len() - 1,
        tasks = shell_quote(&tasks_path.display().to_string()),
    );
    let path = o.out.join("sweep.slurm");
    std::fs::write(&path, script).map_err(io(&path))?;
    Ok((path, runs.len()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_survives_quotes_and_spaces() {
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), r"'it'\''s'");
    }
}
