"""Reproduce a README table from the benchmark command that wrote it.

    python scripts/reproduce.py benchmarks/results/<name>.md [--commit <sha>] [--workdir <dir>]
    python scripts/reproduce.py benchmarks/results/<name>.md --dry-run

Every results file under ``benchmarks/results/`` names the command that wrote it (its
"- Command: `...`" line) and the drlzoo commit(s) of its runs. This script

1. reads both from the file (``--commit`` picks another commit; default: the newest one
   the file names, else HEAD);
2. checks that commit out into a fresh git worktree (``--workdir``, default a temporary
   directory next to the repo), where ``benchmarks/results/`` holds the committed files of
   that commit, without the file's own per-run JSONs, so every run is redone;
3. runs the command there, from the worktree's root, with that worktree's ``src`` first on
   ``PYTHONPATH`` (the code of that commit, whatever is installed);
4. prints the reproduced table next to the committed one.

Long benchmarks stay long (hours for the MuJoCo tables): run it where they can run, and
re-run the same command to continue an interrupted reproduction (the benchmarks are
resumable; ``--workdir`` keeps the worktree).
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Recipe:
    results: Path  # the .md file, relative to the repo root
    command: str  # as the file states it
    commits: list[str]  # drlzoo commits the file names, in the order it names them


def read_recipe(results: Path) -> Recipe:
    """The command and commits a results file states; a clear error if it states none."""
    text = results.read_text()
    m = re.search(r"^- Command[^`]*`([^`]+)`", text, re.M)
    if m is None:
        raise SystemExit(f"reproduce: error: {results} names no '- Command: `...`' line")
    commits = re.findall(r"\b(?:commit|commits)[^\n]*", text)
    shas = [sha for line in commits for sha in re.findall(r"\b[0-9a-f]{7,40}\b", line)]
    rel = results.resolve().relative_to(ROOT) if results.resolve().is_relative_to(ROOT) \
        else results
    return Recipe(rel, m.group(1).strip(), list(dict.fromkeys(shas)))


def newest(commits: list[str]) -> str:
    """The newest of ``commits`` in this repo's history (HEAD if none is known)."""
    known = [c for c in commits if subprocess.run(
        ["git", "-C", str(ROOT), "cat-file", "-e", f"{c}^{{commit}}"],
        capture_output=True).returncode == 0]
    if not known:
        return "HEAD"
    order = subprocess.run(["git", "-C", str(ROOT), "rev-list", "--topo-order", "HEAD"],
                           capture_output=True, text=True, check=True).stdout.split()
    rank = {sha: i for i, sha in enumerate(order)}

    def position(c: str) -> int:
        full = subprocess.run(["git", "-C", str(ROOT), "rev-parse", c], capture_output=True,
                              text=True, check=True).stdout.strip()
        return rank.get(full, len(order))

    return min(known, key=position)


def plan(recipe: Recipe, commit: str, workdir: Path) -> list[str]:
    """What ``main`` does, as lines of text (also the ``--dry-run`` output)."""
    return [f"results file: {recipe.results}",
            f"command:      {recipe.command}",
            f"commit:       {commit} (the file names: {', '.join(recipe.commits) or 'none'})",
            f"worktree:     {workdir}",
            f"run:          cd {workdir} && PYTHONPATH={workdir / 'src'} {recipe.command}"]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("results", type=Path, help="a benchmarks/results/<name>.md file")
    p.add_argument("--commit", default=None)
    p.add_argument("--workdir", type=Path, default=None)
    p.add_argument("--dry-run", action="store_true", help="print the plan, run nothing")
    args = p.parse_args(argv)
    if not args.results.is_file():
        print(f"reproduce: error: no such results file: {args.results}", file=sys.stderr)
        return 2
    recipe = read_recipe(args.results)
    commit = args.commit or newest(recipe.commits)
    if args.dry_run:
        print("\n".join(plan(recipe, commit, args.workdir or Path("<a new temporary dir>"))))
        return 0
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="drlzoo-reproduce-",
                                                    dir=ROOT.parent))
    print("\n".join(plan(recipe, commit, workdir)))
    if not (workdir / ".git").exists():
        if workdir.exists():
            workdir.rmdir()  # the empty temporary dir: git worktree add makes its own
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(workdir),
                        commit], check=True)
        # The Hydra configs ship as the package drlzoo.configs (pyproject's package-dir): point
        # it at this commit's configs/, or an installed drlzoo's would be found instead.
        (workdir / "src" / "drlzoo" / "configs").symlink_to(workdir / "configs")
        # Redo every run: the file's own records and report go, the rest of results/ stays.
        own = workdir / recipe.results
        shutil.rmtree(own.with_suffix(""), ignore_errors=True)
        own.unlink(missing_ok=True)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(workdir / "src"), str(workdir), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run(shlex.split(recipe.command), cwd=workdir, env=env)
    if done.returncode != 0:
        print(f"reproduce: the command exited {done.returncode}; re-run this script with "
              f"--workdir {workdir} to continue", file=sys.stderr)
        return done.returncode
    print(f"\n== committed ({recipe.results}) ==\n{(ROOT / recipe.results).read_text()}")
    print(f"== reproduced ({workdir / recipe.results}) ==\n"
          f"{(workdir / recipe.results).read_text()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
