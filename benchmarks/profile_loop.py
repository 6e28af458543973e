"""Where the full training loop's time goes: py-spy samples of the learner process.

Runs ``python -m torchrl_saev.train +exp=pong algo=a3ctb pretrain=none`` (the loop of
``throughput.py``; ``--sil DEMO_ROOT`` for A3CTB+SIL with the Pong demonstrations in D)
under ``py-spy record --idle --threads --subprocesses``, then prints one JSON object:

- per line of the loop (``Trainer._train``), of ``A3CLearner.update`` and of
  ``SharedParameters.apply``: the learner thread's wall time there, inclusive, as a share
  of the loop's; idle time counts (``--idle``), so waiting for the collector's next batch
  shows as the ``for batch in collector`` line. What a run pays once (``once_s``: the
  actors' start, torch.compile, the last test and checkpoint) is left out;
- ``learner_ms_per_sample`` (the main thread's time inside ``A3CLearner.update_batch`` per
  agent step) against ``floor_ms_per_sample`` (``throughput.floor_samples_per_s``, the
  network's forward+backward on one segment, measured in this process before the run) and
  their ratio ``learner_vs_floor_in_loop``;
- ``top_self``: the functions where the learner process's threads spend their own time.

``--learner UPDATES`` profiles the learner alone instead (``throughput.learner_samples_per_s``:
A3CLearner updates of one 20-step segment, as in the loop, nothing else running), per line
of ``A3CLearner.update``, ``SharedParameters.apply``/``apply_gradients`` and
``TBA3CLoss.forward``, with its samples/s against the floor on the same threads.

Both give the floor with torch's threads and with one: in the loop the collector's worker
takes most of one core, so the learner's intra-op threads share it.

py-spy comes with ``pip install -e '.[bench]'``. Run it alone on the
machine; the sampling itself costs the loop a few percent.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections import Counter
from collections.abc import Iterable
from pathlib import Path

import throughput
import torch

#: the functions whose lines are broken down (py-spy's frame name, file suffix)
BROKEN_DOWN = (
    ("Trainer._train", "training/trainer.py"),
    ("A3CLearner.update", "training/a3c_learner.py"),
    ("SharedParameters.apply", "training/shared_parameters.py"),
)
#: those of the learner alone
LEARNER_BROKEN_DOWN = (
    ("A3CLearner.update", "training/a3c_learner.py"),
    ("SharedParameters.apply", "training/shared_parameters.py"),
    ("SharedParameters.apply_gradients", "training/shared_parameters.py"),
    ("TBA3CLoss.forward", "objectives/tba3c.py"),
)
#: the lines of ``Trainer._train`` a run passes once (start, the last test and checkpoint,
#: the end); a short profiled run would otherwise read them as the loop's cost
ONCE = ("make_collector(", "collector.shutdown()", "self._evaluate_and_save()")
FRAME = re.compile(r"^(?P<func>.+) \((?P<file>[^()]*):(?P<line>\d+)\)$")
ROOT = Path(__file__).resolve().parents[1] / "torchrl_saev"


def py_spy() -> str:
    # the venv's bin first: the benchmark may run as .venv/bin/python without activation
    search = os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")])
    found = shutil.which("py-spy", path=search)
    if found is None:
        raise SystemExit("py-spy is not installed: pip install -e '.[bench]'")
    return found


def record(command: list[str], rate: int, raw: Path) -> str:
    """Samples every thread of ``command`` and its subprocesses, idle ones included, at
    ``rate`` Hz into ``raw`` (py-spy's raw format); returns the command's output."""
    # --nonblocking: py-spy pauses no process to sample it; paused at 200 Hz, the loop ran
    # at a tenth of its speed (80 agent steps/s) with py-spy on a core of its own
    spy = [py_spy(), "record", "--idle", "--threads", "--subprocesses", "--nonblocking"]
    spy += ["--format", "raw", "--rate", str(rate), "--output", str(raw), "--", *command]
    return subprocess.run(spy, check=True, stdout=subprocess.PIPE, text=True).stdout


def loop_command(steps: int, overrides: Iterable[str], out: Path) -> list[str]:
    """The loop of ``throughput.py`` for ``steps`` agent steps, testing out of the way."""
    return [
        sys.executable,
        "-m",
        "torchrl_saev.train",
        "+exp=pong",
        "algo=a3ctb",
        "pretrain=none",
        f"run_dir={out / 'run'}",
        f"total_steps={steps}",
        "eval.at_start=false",
        f"eval.interval={10 * steps}",
        "eval.steps=100",
        "logger.log_interval=2000",
        *overrides,
    ]


def learner_command(updates: int) -> list[str]:
    """``throughput.learner_samples_per_s(updates)`` in a process of its own."""
    code = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import throughput; "
        f"print(throughput.learner_samples_per_s({updates}, 'tf'))"
    )
    return [sys.executable, "-c", code]


def samples(raw: Path) -> list[tuple[int, str, list[str], int]]:
    """``(pid, thread name, frames outermost first, count)`` per stack of py-spy's raw
    output. A stack starts with its process's label and those of its parents (each
    ``process <pid>:"<command line>"``, which may span lines), so stacks are split at
    line-initial labels and the pid is the innermost label's."""
    text = raw.read_text()
    stacks = []
    for chunk in re.split(r"(?m)^(?=process \d+:)", text):
        if not chunk.strip():
            continue
        labels, rest = chunk.split(";thread (", 1)
        pid = int(re.findall(r"(?:^|;)process (\d+):", labels)[-1])
        rest = "thread (" + rest
        stack, count = rest.rstrip().rsplit(" ", 1)
        thread, *frames = stack.split(";")
        stacks.append((pid, thread.split(": ", 1)[-1], frames, int(count)))
    return stacks


def _line_of(frame: str, func: str, suffix: str) -> int | None:
    match = FRAME.match(frame)
    if match and match["func"] == func and match["file"].endswith(suffix):
        return int(match["line"])
    return None


def line_shares(stacks, func: str, suffix: str, source: Path) -> dict[str, float]:
    """Inclusive share of the given stacks' time per line of ``func`` (the innermost
    call of it in each stack), labelled ``<line>: <source text>``."""
    counts: Counter[int] = Counter()
    total = sum(count for *_, count in stacks)
    for *_, frames, count in stacks:
        lines = [line for f in frames if (line := _line_of(f, func, suffix)) is not None]
        if lines:
            counts[lines[-1]] += count
    text = source.read_text().splitlines()
    return {
        f"{line}: {text[line - 1].strip()}": round(count / total, 4)
        for line, count in counts.most_common()
    }


def top_self(stacks, n: int = 25) -> dict[str, float]:
    """The innermost frames with the largest shares of the given stacks' time."""
    counts: Counter[str] = Counter()
    total = sum(count for *_, count in stacks)
    for *_, frames, count in stacks:
        counts[frames[-1] if frames else "(no frame)"] += count
    return {frame: round(count / total, 4) for frame, count in counts.most_common(n)}


def learner_process(stacks) -> int:
    """The pid whose main thread runs ``Trainer._train``."""
    for pid, thread, frames, _ in stacks:
        if thread == "MainThread" and any(f.startswith("Trainer._train ") for f in frames):
            return pid
    raise SystemExit("no sample of Trainer._train: did the run start?")


def once(frames: list[str], train_source: list[str]) -> bool:
    """Whether a stack of ``Trainer._train`` is work a long run pays once: torch.compile's
    (the first calls of the compiled targets and optimizer step) or a line of ``ONCE``."""
    if compiling(frames):
        return True
    lines = [line for f in frames if (line := _line_of(f, *BROKEN_DOWN[0])) is not None]
    return any(text in train_source[lines[-1] - 1] for text in ONCE)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def compiling(frames: list[str]) -> bool:
    """Whether a stack is torch.compile's compiling (the first calls of a compiled
    function); running compiled code passes through dynamo's other files, not this one."""
    return any("torch/_dynamo/convert_frame.py" in f for f in frames)


def floors() -> dict[str, float]:
    """The network's forward+backward floor (ms per sample) on torch's threads and on one."""
    threads = torch.get_num_threads()
    out = {f"floor_ms_per_sample_{threads}_threads": 1e3 / throughput.floor_samples_per_s(100)}
    torch.set_num_threads(1)
    out["floor_ms_per_sample_1_thread"] = 1e3 / throughput.floor_samples_per_s(100)
    torch.set_num_threads(threads)
    return out


def loop_profile(stacks, steps: int, rate: int, floor_ms: float) -> dict:
    """The loop's main thread per line, the learner against ``floor_ms``, the top
    functions of each named thread and of the collector's worker."""
    pid = learner_process(stacks)
    process = [s for s in stacks if s[0] == pid]
    loop = [
        s
        for s in process
        if s[1] == "MainThread" and any(f.startswith("Trainer._train ") for f in s[2])
    ]
    train_source = (ROOT / BROKEN_DOWN[0][1]).read_text().splitlines()
    main_thread = [s for s in loop if not once(s[2], train_source)]
    result: dict = {"loop_s": sum(count for *_, count in main_thread) / rate}
    result["once_s"] = sum(count for *_, count in loop) / rate - result["loop_s"]
    result["agent_steps_per_s"] = steps / result["loop_s"]
    for func, suffix in BROKEN_DOWN:
        result[func] = line_shares(main_thread, func, suffix, ROOT / suffix)
    update_s = sum(
        count
        for *_, frames, count in main_thread
        if any(f.startswith("A3CLearner.update_batch ") for f in frames)
    )
    result["learner_ms_per_sample"] = 1e3 * update_s / rate / steps
    result["learner_vs_floor_in_loop"] = floor_ms / result["learner_ms_per_sample"]
    result["top_self_main"] = top_self(main_thread)
    # OpenMP's and other native threads have no Python name (py-spy: "thread (<tid>)")
    named = {s[1] for s in process if not s[1].startswith("thread (")}
    for thread in sorted(named - {"MainThread"}):
        result[f"top_self_{thread}"] = top_self([s for s in process if s[1] == thread], n=10)
    # the collector's worker: the env steps and the actors' forward on the other core
    for worker in sorted({s[0] for s in stacks} - {pid}):
        worker_main = [s for s in stacks if s[0] == worker and s[1] == "MainThread"]
        result[f"top_self_process_{worker}"] = top_self(worker_main, n=15)
    return result


def learner_profile(stacks) -> dict:
    """The learner's updates (after their compilation) per line of its functions."""
    updates = [
        s
        for s in stacks
        if s[1] == "MainThread"
        and any(f.startswith("A3CLearner.update ") for f in s[2])
        and not compiling(s[2])
    ]
    result = {
        func: line_shares(updates, func, suffix, ROOT / suffix)
        for func, suffix in LEARNER_BROKEN_DOWN
    }
    result["top_self"] = top_self(updates)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=16_000)
    parser.add_argument("--rate", type=int, default=50, help="py-spy samples per second")
    parser.add_argument("--sil", metavar="DEMO_ROOT", help="A3CTB+SIL, Pong's demos in D")
    parser.add_argument("--learner", type=int, metavar="UPDATES", help="the learner alone")
    parser.add_argument("--out", type=Path, help="keep py-spy's raw file here")
    args = parser.parse_args()
    result: dict = {"rate_hz": args.rate, "threads": torch.get_num_threads(), **floors()}
    floor_ms = result[f"floor_ms_per_sample_{result['threads']}_threads"]
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        if args.learner:
            raw = out / "learner.txt"
            printed = record(learner_command(args.learner), args.rate, raw)
            # py-spy prints its own lines beside the command's: the rate is the number
            rate = next(float(line) for line in printed.splitlines() if _is_number(line))
            result["learner_updates"] = args.learner
            result["learner_samples_per_s"] = rate
            result["learner_vs_floor"] = floor_ms / (1e3 / rate)
            result.update(learner_profile(samples(raw)))
        else:
            overrides = []
            if args.sil:
                overrides = ["algo=a3ctb_sil", f"demos.root={args.sil}", "demos.download=false"]
            raw = out / "loop.txt"
            record(loop_command(args.steps, overrides, out), args.rate, raw)
            stacks = samples(raw)
            result.update({"steps": args.steps, "sil": bool(args.sil)})
            result.update(loop_profile(stacks, args.steps, args.rate, floor_ms))
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
