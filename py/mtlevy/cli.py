"""The ``mtlevy`` command line: ``mtlevy demo``, with more subcommands as the project grows."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Literal

import tyro


def demo(out: Path = Path("out/demo"), envs_per_task: int = 500, steps: int = 6000, seed: int = 0) -> None:
    """Run the explorer on MT10 with synthetic learning progress; write a summary and a PNG.

    Args:
        out: Folder for summary.txt and explorer_demo.png.
        envs_per_task: Envs per MT10 task.
        steps: Vector steps to run.
        seed: Seed of the explorer and of the synthetic progress.
    """
    from mtlevy.demo import run_demo

    run_demo(out, envs_per_task=envs_per_task, steps=steps, seed=seed)


def figure(
    name: tyro.conf.Positional[Literal["levy"]],
    out: Path = Path("out/figures"),
    steps: int = 1000,
    walks: int = 20,
    seed: int = 0,
) -> None:
    """Draw one of the paper's figures: `levy` = Lévy flight vs Brownian motion and Lomax walks (Fig. 2).

    Args:
        name: Which figure.
        out: Folder for the PNG and the CSV of coverage numbers.
        steps: Steps per walk.
        walks: Walks per kind averaged in the CSV.
        seed: Random seed.
    """
    from mtlevy.analysis.levy import run_figure

    run_figure(out, n_steps=steps, n_walks=walks, seed=seed)


def chain(
    out: Path = Path("out/chain"),
    lengths: tuple[int, ...] = (2, 4, 6, 8, 10, 12),
    seeds: int = 16,
    seed: int = 0,
) -> None:
    """The multi-task chain (paper Fig. 3): episodes to solve every task, alone vs sharing task i-1.

    Args:
        out: Folder for chain.png and chain.csv.
        lengths: Chain lengths (number of tasks) to run.
        seeds: Independent repetitions per length.
        seed: Random seed.
    """
    from mtlevy.analysis.chain import run_chain

    run_chain(out, lengths=lengths, n_seeds=seeds, seed=seed)


def train(cfg) -> None:
    """Train multi-head SAC with MT-Lévy or baselines on MT10 (several methods x seeds in one job).

    Defaults are the paper's; `--preset smoke` starts from the short CPU job that `./dev train` runs.
    `--out DIR --resume` continues a killed job with its saved settings.
    """
    _run_train(cfg, given=None)


def _run_train(cfg, given: set[str] | None) -> None:
    """Runs the job ``cfg``; ``given``: the flags set on the command line (what ``--resume`` checks)."""
    import jax

    from mtlevy.train import Trainer, format_summary, job_config

    cfg = job_config(cfg, given)  # with --resume, the saved job's settings (its device among them)
    os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")  # MuJoCo Warp shares the GPU
    os.environ.setdefault("NCCL_NVLS_ENABLE", "0")  # no NVLink multicast (NCCL under shard="envs")
    if cfg.verbose:
        os.environ["MTLEVY_VERBOSE"] = "1"  # Warp's banner and module loads (mtlevy.envs.warp_init)
    if cfg.device == "cpu":
        jax.config.update("jax_platforms", "cpu")
    if cfg.distributed:  # coordinator, process count and id from the environment (or a cluster)
        jax.distributed.initialize()
    print(format_summary(Trainer(cfg).run()))


def _train_cli(args: list[str]) -> None:
    """``mtlevy train [--preset NAME] ARGS``: the config from the preset's values and the flags."""
    import dataclasses

    from mtlevy.train import PRESETS, TrainConfig

    args, preset = list(args), "paper"
    for i, a in enumerate(args):
        if a == "--preset" or a.startswith("--preset="):
            preset = a.split("=", 1)[1] if "=" in a else (args[i + 1] if i + 1 < len(args) else "")
            del args[i : i + (1 if "=" in a else 2)]
            break
    if preset not in PRESETS:
        raise ValueError(f"preset: unknown preset {preset!r}; expected one of {', '.join(PRESETS)}")
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    given = set()
    for a in args:
        name = a[2:].split("=", 1)[0].replace("-", "_") if a.startswith("--") else ""
        name = name if name in fields else name.removeprefix("no_")
        if name in fields:
            given.add(name)
    if preset != "paper":  # a preset's own values count as given, as if typed
        base = PRESETS["paper"]
        given |= {f for f in fields if getattr(PRESETS[preset], f) != getattr(base, f)}
    cfg = tyro.cli(
        TrainConfig, args=args, default=PRESETS[preset], prog="mtlevy train", description=train.__doc__
    )
    _run_train(cfg, given)


def plot(run_dirs: tyro.conf.Positional[tuple[Path, ...]], out: Path | None = None) -> None:
    """Learning curves of training runs (mean over seeds, 95% stratified-bootstrap band) as PNGs.

    Args:
        run_dirs: Training output folders (``mtlevy train --out``).
        out: Folder for the PNGs (default: the first run folder's ``plots``).
    """
    from mtlevy.plot import plot as run

    for p in run(list(run_dirs), out):
        print(p)


def compare(run_dirs: tyro.conf.Positional[tuple[Path, ...]], reps: int = 50_000) -> None:
    """Results table of training jobs: mean and IQM of final success with 95% bootstrap CIs, P(improvement).

    Args:
        run_dirs: Training output folders (``mtlevy train --out``); each run counts at its final evaluation.
        reps: Bootstrap resamples per interval.
    """
    from mtlevy.compare import compare as run

    print(run(list(run_dirs), reps=reps))


def keystates(
    run_dirs: tyro.conf.Positional[tuple[Path, ...]],
    out: Path | None = None,
    task: str | None = None,
    before_threshold: bool = False,
) -> None:
    """Key-state distances per method (paper Fig. 4) from training runs' logs: PNG and CSV.

    Args:
        run_dirs: Training output folders (``mtlevy train --out``).
        out: Folder for keystates.png and keystates.csv (default: the first run folder's ``plots``).
        task: One MT10 task (e.g. pick-place) instead of the mean over tasks.
        before_threshold: Only training episodes before the task's success rate first passed rho_bar
            (as the paper measures).
    """
    from mtlevy.analysis.keystates import run_keystates

    run_keystates(list(run_dirs), out, task, before_threshold)


def render(
    run_dir: tyro.conf.Positional[Path],
    task: str,
    method: str | None = None,
    seed: int | None = None,
    head: str | None = None,
    policy: Literal["mean", "sample", "mt-levy"] = "mean",
    steps: int | None = None,
    variation: int = 0,
    out: Path | None = None,
    fps: int = 20,
    width: int = 400,
    height: int = 300,
    camera: str = "scene",
    video: bool = True,
    gl: Literal["auto", "egl", "osmesa"] = "auto",
    device: Literal["cpu", "cuda"] = "cpu",
) -> None:
    """Roll out a trained policy on one MT10 scene: animated GIF and end-effector trajectory (PNG, CSV).

    Args:
        run_dir: Training output folder (``mtlevy train --out``), or one run's folder inside it.
        task: The scene (an MT10 task, e.g. pick-place).
        method: Which run's actor: its method (default: the job's first).
        seed: Which run's actor: its seed (default: the job's first).
        head: Policy head to act with (default: the task's own; paper Fig. 5 uses another task's).
        policy: mean action, a fresh sample each step, or MT-Lévy's exploration (holds included).
        steps: Steps to roll out (default: the run's horizon).
        variation: The scene's Meta-World variation, in [0, 50).
        out: Output folder (default: RUN_DIR/render).
        fps: Frames per second of the GIF.
        width: Frame width in pixels.
        height: Frame height in pixels.
        camera: ``scene`` (a view of robot and table) or one of the scene's named cameras.
        video: Write the GIF (``--no-video``: only the trajectory CSV and PNG).
        gl: OpenGL backend (auto: EGL first on a GPU host, else OSMesa; each tried in turn).
        device: Where the simulation and the actor run.
    """
    import sys

    import jax

    if device == "cpu":
        jax.config.update("jax_platforms", "cpu")
    from mtlevy.analysis.render import run_render

    res = run_render(run_dir, task, method=method, seed=seed, head=head, policy=policy, steps=steps,
                     variation=variation, out=out, fps=fps, width=width, height=height, camera=camera,
                     video=video, gl=gl, device=device)  # fmt: skip
    if res.video_error:
        sys.exit(1)


COMMANDS = {"demo": demo, "figure": figure, "chain": chain, "keystates": keystates}
COMMANDS.update(train=train, plot=plot, compare=compare, render=render)


def _annotate_train() -> None:
    """``train``'s config type for ``mtlevy --help`` (the listing; ``mtlevy train`` parses itself)."""
    from typing import Annotated

    from mtlevy.train import TrainConfig

    train.__annotations__ = {"cfg": Annotated[TrainConfig, tyro.conf.arg(name="")], "return": None}


_annotate_train()


def main(argv: list[str] | None = None) -> None:
    """The CLI. A bad setting or input ends it with one line ``mtlevy: error: ...`` and status 2
    (``MTLEVY_DEBUG=1`` shows the traceback)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        if argv[:1] == ["train"]:
            _train_cli(argv[1:])
        else:
            tyro.extras.subcommand_cli_from_dict(COMMANDS, args=argv, prog="mtlevy")
    except (ValueError, TypeError, OSError) as e:
        if os.environ.get("MTLEVY_DEBUG") == "1":
            raise
        print(f"mtlevy: error: {e}", file=sys.stderr)
        sys.exit(2)
    except KeyboardInterrupt:
        print("mtlevy: interrupted (a training job continues with --out DIR --resume)", file=sys.stderr)
        sys.exit(130)


if __name__ == "__main__":
    main()
