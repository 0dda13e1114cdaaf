"""The ``telecoop`` command (also ``python -m telecoop``), built on click.

    telecoop list                         the envs: ids, one line each, kwargs with defaults
    telecoop docs [--write]               check (or rewrite) the README's generated env tables
    telecoop demo TeleCoop/DrillWood-v0   one episode of the scripted (or a shipped learned) operator
        [--operator scripted|NAME] [--controller fic|ic|ic_critical] [--seed 0]
        [--video out.mp4] [--viewer] [--max-steps N]
    telecoop compare [--quick]            the main job: FIC vs IC (python -m benchmarks.fic_vs_ic),
                                          then results/report.md and the README's headline
    telecoop bench NAME [ARGS...]         one benchmark (python -m benchmarks.NAME ARGS...);
                                          with no NAME, or --help, the list, one line each
    telecoop record TeleCoop/ViaPointReach-v0 --operator scripted --episodes 20
        [--dataset telecoop/viapointreach/scripted-v0] [--seed 0] [--controller fic]
                                          record an operator's episodes as a Minari dataset
    telecoop teleop TeleCoop/DrillWood-v0 --device keyboard|mouse|spacemouse|forcedimension|haply|scripted [--link tcp://H:P] [--arm left]
        [--delay S --bandwidth HZ --loss P] [--controller fic] [--seconds 60] [--no-viewer] [--dataset ID]
                                          a person at a device drives one arm, in real time
    telecoop keys FOLDER --name replica|master   a CURVE key pair for the link
    telecoop train [ARGS...]              python -m learned_operators.train ARGS...
    telecoop evaluate [ARGS...]           python -m learned_operators.evaluate ARGS...
    telecoop sweep [ARGS...]              python -m learned_operators.sweep ARGS... (configs x seeds, on Ray)

``demo --video`` renders offscreen (set ``MUJOCO_GL=egl`` or ``osmesa`` where there is
no display) and writes an MP4 with imageio-ffmpeg (the video extra); ``--viewer`` opens
MuJoCo's interactive viewer (``render_mode="human"``), which needs a display.
"""

from __future__ import annotations

import ast
import importlib
import pathlib
import pkgutil
import time
from typing import Any

import click
import gymnasium as gym

import telecoop_envs
from controllers.registry import CONTROLLERS
from telecoop_envs.env_docs import GENERATED_BLOCKS, env_kwargs, summary, with_tables

PASS_THROUGH = {"ignore_unknown_options": True, "allow_extra_args": True, "help_option_names": []}


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
def main() -> None:
    """TeleCoop: dual-arm tele-cooperation envs with FIC and IC (see the README)."""


@main.command("list")
@click.option("--kwargs/--no-kwargs", "show_kwargs", default=True, help="list each env's kwargs and defaults")
def list_envs(show_kwargs: bool) -> None:
    """The registered envs."""
    for env_id, (_, steps, _) in telecoop_envs.ENVIRONMENTS.items():
        click.echo(f"{env_id}  ({steps} steps)  {summary(env_id)}")
        if show_kwargs:
            for name, default in env_kwargs(env_id).items():
                click.echo(f"    {name} = {default!r}")


@main.command()
@click.option(
    "--root", type=click.Path(exists=True, file_okay=False, path_type=pathlib.Path), default=".", show_default=True, help="the repository"
)
@click.option("--write", is_flag=True, help="rewrite the generated env tables (default: check them)")
def docs(root: pathlib.Path, write: bool) -> None:
    """Check (or rewrite) the env table of the README and the kwarg tables of
    docs/environments.md against the code."""
    for document in GENERATED_BLOCKS:
        path = root / document
        text = path.read_text()
        try:
            fresh = with_tables(document, text)
        except ValueError as exc:
            raise click.ClickException(f"{path}: {exc}") from exc
        if write:
            path.write_text(fresh)
            click.echo(f"wrote the env tables into {path}")
        elif fresh != text:
            raise click.ClickException(f"the env tables in {path} are out of date: run telecoop docs --write")
        else:
            click.echo(f"the env tables in {path} match the code")


@main.command()
@click.argument("env_id", type=click.Choice(sorted(telecoop_envs.ENVIRONMENTS)))
@click.option("--operator", default="scripted", show_default=True, help="scripted, or a shipped policy's name")
@click.option("--controller", type=click.Choice(sorted(CONTROLLERS)), default="fic", show_default=True)
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--video", type=click.Path(dir_okay=False, path_type=pathlib.Path), default=None, help="write an MP4 of the episode")
@click.option("--viewer", is_flag=True, help="show the episode in MuJoCo's viewer at real-time pace (needs a display)")
@click.option("--max-steps", type=click.IntRange(min=1), default=None, help="end the episode after this many steps")
@click.option(
    "--camera", default=None,
    help="a named camera (overview, left/tool, right/tool, left/follow, right/follow, the task's own); default: the task's",
)  # fmt: skip
@click.option("--overlays", is_flag=True, help="draw the set-points and the measured (red) and commanded (blue) forces")
def demo(
    env_id: str,
    operator: str,
    controller: str,
    seed: int,
    video: pathlib.Path | None,
    viewer: bool,
    max_steps: int | None,
    camera: str | None,
    overlays: bool,
) -> None:
    """One episode of ENV_ID driven by an operator; prints its return and outcome."""
    from tqdm import tqdm

    from learned_operators.operators import make_operator

    if video is not None and viewer:
        raise click.UsageError("choose one of --video and --viewer")
    render_mode = "human" if viewer else ("rgb_array" if video is not None else None)
    if render_mode is None and (camera is not None or overlays):
        raise click.UsageError("--camera and --overlays need --video or --viewer")
    try:
        env = gym.make(
            env_id,
            max_episode_steps=max_steps,  # None: the registered length
            controller=controller,
            render_mode=render_mode,
            render_camera=camera,
            render_overlays=overlays,
        )
    except ValueError as exc:
        raise click.BadParameter(str(exc), param_hint="--camera") from exc
    try:
        agent = make_operator(operator, env_id, env, seed)
    except (ValueError, FileNotFoundError) as exc:
        env.close()
        raise click.BadParameter(str(exc), param_hint="--operator") from exc
    frames: list[Any] = []
    observation, info = env.reset(seed=seed)
    if hasattr(agent, "reset"):
        agent.reset()
    total, done = 0.0, False
    step_time = float(env.unwrapped.dt)  # type: ignore[attr-defined]
    with tqdm(total=env.spec.max_episode_steps if env.spec else None, desc=env_id, unit="step") as bar:
        while not done:
            started = time.perf_counter()
            if video is not None:  # the viewer (render_mode="human") is redrawn by step itself
                frames.append(env.render())
            observation, reward, terminated, truncated, info = env.step(agent.act(observation))
            total += float(reward)
            done = terminated or truncated
            bar.update()
            if viewer:  # at the pace of the simulated time, for a person to watch
                time.sleep(max(0.0, step_time - (time.perf_counter() - started)))
    env.close()
    if video is not None:
        _write_video(video, frames, int(env.metadata.get("render_fps", 10)))
        click.echo(f"wrote {video} ({len(frames)} frames)")
    outcome = info.get("failure") or ("success" if info.get("is_success") else "not solved")
    click.echo(f"return {total:.2f}, {outcome}")


def _write_video(path: pathlib.Path, frames: list[Any], fps: int) -> None:
    try:
        import imageio_ffmpeg
    except ImportError as exc:
        raise click.ClickException('--video needs the video extra: pip install -e ".[video]"') from exc
    path.parent.mkdir(parents=True, exist_ok=True)
    height, width = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, macro_block_size=1)
    writer.send(None)
    for frame in frames:
        writer.send(frame.tobytes())
    writer.close()


@main.command(context_settings=PASS_THROUGH)
@click.pass_context
def compare(context: click.Context) -> None:
    """The main job, FIC vs IC (arguments go to benchmarks.fic_vs_ic, e.g. --quick), then
    the report; with the default output folder and the full run, the README's headline too
    (a --quick run writes into results/quick and its own report only)."""
    from benchmarks import fic_vs_ic, report

    fic_vs_ic.main(list(context.args))
    readme = pathlib.Path("README.md")
    full_default = not {"--out", "--tracking-only", "--quick"} & set(context.args)
    if full_default and readme.is_file():
        report.write_report(fic_vs_ic.DEFAULT_RESULTS, readme)


def _benchmarks() -> dict[str, tuple[str, str]]:
    """Every benchmark (a module of ``benchmarks`` with a ``main``, or a package whose
    ``__main__`` has one) by name: the module to run, and the first line of its docstring
    (read from the source, so listing them imports none)."""
    import benchmarks

    folder = pathlib.Path(benchmarks.__path__[0])
    listing = {}
    for module in pkgutil.iter_modules(benchmarks.__path__):
        runnable, documented = (
            (folder / module.name / "__main__.py", folder / module.name / "__init__.py")
            if module.ispkg
            else (folder / f"{module.name}.py",) * 2
        )
        if not runnable.is_file():
            continue
        if any(isinstance(node, ast.FunctionDef) and node.name == "main" for node in ast.parse(runnable.read_text()).body):
            docstring = ast.get_docstring(ast.parse(documented.read_text())) or ""
            target = f"benchmarks.{module.name}" + (".__main__" if module.ispkg else "")
            listing[module.name] = (target, docstring.split("\n\n")[0].replace("\n", " "))
    return dict(sorted(listing.items()))


@main.command(context_settings=PASS_THROUGH)
@click.argument("name", required=False)
@click.pass_context
def bench(context: click.Context, name: str | None) -> None:
    """One benchmark by NAME (the arguments after it go to it; NAME --help lists them).
    With no NAME, or --help, the benchmarks, one line each."""
    listing = _benchmarks()
    if name is None or name in ("-h", "--help"):
        click.echo("Usage: telecoop bench NAME [ARGS...]   (python -m benchmarks.NAME ARGS...; NAME --help for its options)\n")
        width = max(len(n) for n in listing)
        for benchmark, (_, line) in listing.items():
            click.echo(f"  {benchmark:{width}s}  {line}")
        return
    if name not in listing:
        raise click.BadParameter(f"{name!r} is not a benchmark; choose one of {', '.join(listing)}", param_hint="NAME")
    importlib.import_module(listing[name][0]).main(list(context.args))


@main.command()
@click.argument("env_id", type=click.Choice(sorted(telecoop_envs.ENVIRONMENTS)))
@click.option(
    "--operator", default="scripted", show_default=True, help="scripted, random, a scripted operator's or a shipped policy's name"
)
@click.option("--episodes", type=click.IntRange(min=1), default=20, show_default=True)
@click.option("--dataset", "dataset_id", default=None, help="the dataset id (default telecoop/<task>/<operator>-v0)")
@click.option("--seed", type=int, default=0, show_default=True, help="the first episode's reset seed (then seed+1...)")
@click.option("--controller", type=click.Choice(sorted(CONTROLLERS)), default=None, help="the replica's controller (default: the env's)")
@click.option("--max-steps", type=click.IntRange(min=1), default=None, help="episode length in steps (default: the registered one)")
def record(
    env_id: str, operator: str, episodes: int, dataset_id: str | None, seed: int, controller: str | None, max_steps: int | None
) -> None:
    """Record EPISODES episodes of an operator on ENV_ID as a Minari dataset
    (learned_operators.datasets; needs the datasets extra)."""
    from learned_operators.datasets import record_dataset

    kwargs = {} if controller is None else {"controller": controller}
    try:
        dataset = record_dataset(
            env_id, operator, episodes, dataset_id=dataset_id, seed=seed, env_kwargs=kwargs, max_episode_steps=max_steps
        )
    except (ValueError, FileNotFoundError, ImportError) as exc:
        raise click.ClickException(str(exc)) from exc
    click.echo(f"wrote {dataset.spec.dataset_id}: {dataset.total_episodes} episodes, {dataset.total_steps} steps")


@main.command()
@click.argument("env_id", type=click.Choice(sorted(telecoop_envs.ENVIRONMENTS)))
@click.option(
    "--device", type=click.Choice(["keyboard", "mouse", "spacemouse", "forcedimension", "haply", "scripted"]), default=None,
    help="the person's device here [default: keyboard, unless --link]",
)  # fmt: skip
@click.option("--link", default=None, help="tcp://host:port: the master runs in another process (python -m telecoop.station)")
@click.option("--keys", type=click.Path(file_okay=False), default=None, help="CURVE keys for --link: replica.key_secret, masters' *.key")
@click.option("--arm", type=click.Choice(["left", "right"]), default="left", show_default=True, help="the arm the person drives")
@click.option("--controller", type=click.Choice(sorted(CONTROLLERS)), default="fic", show_default=True)
@click.option("--delay", type=click.FloatRange(min=0.0), default=0.0, show_default=True, help="added one-way delay, s")
@click.option("--bandwidth", type=click.FloatRange(min=0.0, min_open=True), default=1000.0, show_default=True, help="channel rate, Hz")
@click.option("--loss", type=click.FloatRange(min=0.0, max=1.0, max_open=True), default=0.0, show_default=True, help="packet loss")
@click.option("--passivity", type=click.Choice(["none", "tdpa", "tdpa_er"]), default="none", show_default=True)
@click.option("--seconds", type=click.FloatRange(min=0.0, min_open=True), default=60.0, show_default=True, help="session length")
@click.option("--viewer/--no-viewer", default=True, help="show MuJoCo's viewer (needs a display)")
@click.option("--camera", default=None, help="the viewer's camera [default: <arm>/follow, which keeps the driven tool in view]")
@click.option("--dataset", default=None, help="record the session as this Minari dataset (needs the datasets extra)")
@click.option(
    "--link-timeout", type=click.FloatRange(min=0.0, min_open=True), default=5.0, show_default=True,
    help="s without a packet from the master process that end a --link session",
)  # fmt: skip
def teleop(
    env_id: str, device: str | None, link: str | None, keys: str | None, arm: str, controller: str, delay: float, bandwidth: float,
    loss: float, passivity: str, seconds: float, viewer: bool, camera: str | None, dataset: str | None, link_timeout: float,
) -> None:  # fmt: skip
    """A person at DEVICE (or a master process across --link) drives one arm of ENV_ID in
    haptic mode, paced to the wall clock (telecoop.teleop; keys for the keyboard device:
    telecoop.devices.keyboard; for the mouse: telecoop.devices.mouse). Q in the viewer,
    closing its window, Ctrl-C, SIGTERM, a divergence or a master silent for
    --link-timeout end the session as its time does: the report, and the recording (its
    last step marked truncated when cut short). Exit code: 0 (time up, the episode over,
    Q, the viewer closed), 1 (an error before the session ran), 2 (the simulation
    diverged), 3 (the link lost), 130 (interrupted)."""
    from telecoop.teleop import run_teleop

    if device is None and link is None:
        device = "keyboard"
    try:
        report = run_teleop(
            env_id, device=device, link=link, keys=keys, arm=arm, controller=controller, delay=delay, bandwidth=bandwidth, loss=loss,
            passivity=passivity, seconds=seconds, viewer=viewer, camera=camera, dataset=dataset, link_timeout=link_timeout,
            status=click.echo,
        )  # fmt: skip
    except (ValueError, ImportError, RuntimeError, TimeoutError) as exc:
        raise click.ClickException(str(exc)) from exc
    click.echo(report.summary())
    if report.exit_code:
        raise SystemExit(report.exit_code)


@main.command()
@click.argument("folder", type=click.Path(file_okay=False, path_type=pathlib.Path))
@click.option("--name", type=click.Choice(["replica", "master"]), required=True, help="whose key pair")
def keys(folder: pathlib.Path, name: str) -> None:
    """Write a CURVE key pair for one side of a link into FOLDER: NAME.key (public: copy it
    to the other side's folder) and NAME.key_secret (keep it)."""
    from telecoop.link import write_key_pair

    public, secret = write_key_pair(folder, name)
    click.echo(f"wrote {public} (public) and {secret} (secret)")


@main.command(context_settings=PASS_THROUGH)
@click.pass_context
def train(context: click.Context) -> None:
    """Train an operator (arguments go to learned_operators.train; --help lists them)."""
    from learned_operators import train as training

    training.main(list(context.args))


@main.command(context_settings=PASS_THROUGH)
@click.pass_context
def evaluate(context: click.Context) -> None:
    """Evaluate operators (arguments go to learned_operators.evaluate; --help lists them)."""
    from learned_operators import evaluate as evaluation

    evaluation.main(list(context.args))


@main.command(context_settings=PASS_THROUGH)
@click.pass_context
def sweep(context: click.Context) -> None:
    """Train configs x seeds, each run a task (Ray, processes or serial; arguments go to
    learned_operators.sweep; --help lists them)."""
    from learned_operators import sweep as sweeping

    sweeping.main(list(context.args))
