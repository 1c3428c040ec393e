"""The Python module against the CLI, and its contract: shapes, dtypes,
errors, threads, Ctrl-C. The GPU cases need an adapter (lavapipe in CI)
and fail without one, as the Rust suite's do.

Run from the repository root after `cargo build --release` and
`pip install ./python`: `python3 -m pytest python/tests`.
"""

import json
import re
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import gpu_align

ROOT = Path(__file__).resolve().parents[2]
CLI = Path(os.environ.get("GPU_ALIGN_BIN", ROOT / "target" / "release" / "gpu-align"))


def genes(count, seed=7):
    return np.random.default_rng(seed).random((count, gpu_align.GENES))


def cli_fitness(tmp_path, genotypes, *args):
    """`gpu-align evaluate --json` on the same genotypes: (P, trials) float32."""
    path = tmp_path / "genotypes.json"
    path.write_text(json.dumps([{"genes": [float(np.float32(g)) for g in row]} for row in genotypes]))
    out = subprocess.run(
        [str(CLI), "evaluate", "--genotype", str(path), "--json", *args],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return np.array([[t["fitness"] for t in g["trials"]] for g in json.loads(out)], dtype=np.float32)


@pytest.fixture(scope="module")
def model():
    return gpu_align.Model()


@pytest.mark.parametrize("backend", ["cpu", "gpu"])
def test_equals_the_cli_bit_for_bit(tmp_path, model, backend):
    g = genes(5).astype(np.float32)
    ours = model.evaluate(g, seed=3, first_trial=16, trials=4, backend=backend)
    theirs = cli_fitness(tmp_path, g, "--seed", "3", "--first-trial", "16", "--trials", "4", "--backend", backend)
    assert ours.dtype == np.float32
    np.testing.assert_array_equal(ours, theirs)


def test_overrides_reach_the_model(tmp_path):
    g = genes(3).astype(np.float32)
    model = gpu_align.Model(robots=6, channel_medium="ideal", **{"arena.steps": 300})
    assert (model.robots, model.steps) == (6, 300)
    assert 'medium = "ideal"' in model.config_toml()
    theirs = cli_fitness(tmp_path, g, "--robots", "6", "--medium", "ideal", "--steps", "300", "--trials", "2", "--backend", "cpu")
    np.testing.assert_array_equal(model.evaluate(g, trials=2, backend="cpu"), theirs)
    # A dict of sections and a TOML file give the same model.
    as_dict = gpu_align.Model({"arena": {"robots": 6, "steps": 300}, "channel": {"medium": "ideal"}})
    config = tmp_path / "config.toml"
    config.write_text(model.config_toml())
    from_file = gpu_align.Model(config)
    for other in (as_dict, from_file):
        np.testing.assert_array_equal(other.evaluate(g, trials=2, backend="cpu"), theirs)


def test_shorthands_are_the_cli_model_flags():
    # One list: every model flag of `gpu-align evaluate --help` is a
    # keyword, named as the flag with underscores, setting the flag's key.
    help_text = subprocess.run([str(CLI), "evaluate", "--help"], capture_output=True, text=True, check=True).stdout
    flags = set(re.findall(r"^\s+--([a-z-]+)", help_text, re.M))
    for keyword, key in gpu_align.SHORTHANDS.items():
        assert keyword.replace("_", "-") in flags, keyword
        assert key.endswith("." + keyword), (keyword, key)
    model = gpu_align.Model(message="heading", heading_noise=30, arena_steps=300)
    assert "heading_noise = 30.0" in model.config_toml()


def test_heading_messages_reach_both_backends_and_the_trace(tmp_path):
    # SPEC v5: a signal carries the sender's heading; the CLI, both
    # backends and the trace's latched sector.
    g = genes(3).astype(np.float32)
    model = gpu_align.Model(robots=6, channel_message="heading", channel_heading_noise=30, arena_steps=300)
    assert 'message = "heading"' in model.config_toml()
    theirs = cli_fitness(
        tmp_path, g, "--robots", "6", "--message", "heading", "--heading-noise", "30",
        "--steps", "300", "--trials", "2", "--backend", "cpu",
    )
    cpu = model.evaluate(g, trials=2, backend="cpu")
    np.testing.assert_array_equal(cpu, theirs)
    np.testing.assert_array_equal(model.evaluate(g, trials=2, backend="gpu"), cpu)
    paper = gpu_align.Model(robots=6, arena_steps=300)
    assert not np.array_equal(paper.evaluate(g, trials=2, backend="cpu"), cpu)
    trace = model.trace(g[0], backend="cpu", frame=False)
    assert set(np.unique(trace["sector"]).tolist()) <= set(range(8))
    gray = trace["in1"] | (trace["in2"] << 1) | (trace["in3"] << 2)
    np.testing.assert_array_equal(trace["sector"] ^ (trace["sector"] >> 1), gray)
    assert "sector" not in paper.trace(g[0], backend="cpu", frame=False)
    with pytest.raises(ValueError, match="heading_noise"):
        gpu_align.Model(channel_heading_noise=200)
    with pytest.raises(ValueError, match="compass"):
        gpu_align.Model(channel_message="compass")


def test_the_swarm_options_reach_both_backends():
    # SPEC v4: the disc layout and the two fitness options, bit for bit on both backends.
    g = genes(4).astype(np.float32)
    for options in ({"fitness_pairs": "earshot"}, {"fitness_measure": "order"}):
        model = gpu_align.Model(layout="disc", robots=12, arena_layout_seed=3, arena_steps=200, **options)
        cpu = model.evaluate(g, trials=3, backend="cpu")
        np.testing.assert_array_equal(model.evaluate(g, trials=3, backend="gpu"), cpu)
        assert np.all((cpu >= 0) & (cpu <= 1))
    with pytest.raises(ValueError, match="earshot"):
        gpu_align.Model(layout="line", robots=2, arena_spacing_m=1.0, fitness_pairs="earshot")


def test_gpu_exact_is_a_keyword():
    # Exact shaders: the CPU path's bits; fused: the driver's own
    # compilation, which on lavapipe contracts nothing either, so the two
    # agree to rounding here and the description says which ran.
    g = genes(6).astype(np.float32)
    exact = gpu_align.Model(robots=4, steps=200)
    fused = gpu_align.Model(robots=4, steps=200, gpu_exact=False)
    cpu = exact.evaluate(g, trials=3, backend="cpu")
    np.testing.assert_array_equal(exact.evaluate(g, trials=3, backend="gpu"), cpu)
    np.testing.assert_allclose(fused.evaluate(g, trials=3, backend="gpu"), cpu, atol=1e-3)
    assert "exact" in exact.describe("gpu") and "fused" in fused.describe("gpu")


def test_shapes_and_dtypes(model):
    g = genes(4)
    assert model.evaluate(g, trials=3, backend="cpu").shape == (4, 3)
    one = model.evaluate(g[0], trials=3, backend="cpu")
    assert one.shape == (3,) and one.dtype == np.float32
    # float64, float32, lists and non-contiguous views all give the same numbers.
    g32 = g.astype(np.float32)
    base = model.evaluate(g32, trials=2, backend="cpu")
    np.testing.assert_array_equal(model.evaluate(g32.astype(np.float64), trials=2, backend="cpu"), base)
    np.testing.assert_array_equal(model.evaluate(g32.tolist(), trials=2, backend="cpu"), base)
    wide = np.zeros((4, 2 * gpu_align.GENES), dtype=np.float32)
    wide[:, ::2] = g32
    np.testing.assert_array_equal(model.evaluate(wide[:, ::2], trials=2, backend="cpu"), base)
    assert model.evaluate(np.zeros((0, gpu_align.GENES)), trials=2, backend="cpu").shape == (0, 2)


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.full((2, 181), 0.5), "shape"),
        (np.full((2, 2, 182), 0.5), "shape"),
        (np.full((2, 182), np.nan), "NaN"),
        (np.full((2, 182), 1.5), "outside"),
        (np.full((2, 182), -0.1), "outside"),
        (["a"] * 182, "numbers"),
    ],
)
def test_bad_genes_raise_value_error(model, bad, message):
    with pytest.raises(ValueError, match=message):
        model.evaluate(bad, backend="cpu")


def test_bad_calls_raise_value_error(model, tmp_path):
    g = genes(1)
    with pytest.raises(ValueError, match="backend"):
        model.evaluate(g, backend="tpu")
    with pytest.raises(ValueError, match="trials"):
        model.evaluate(g, trials=0)
    with pytest.raises(ValueError, match="32 bits"):
        model.evaluate(g, first_trial=2**32 - 2, trials=4)
    with pytest.raises(ValueError, match="threshold"):
        model.polarisation(g, threshold=-1.0, backend="cpu")
    with pytest.raises(ValueError, match="one genotype"):
        model.trace(genes(2), backend="cpu")
    with pytest.raises(ValueError, match="channel.medium"):
        gpu_align.Model(channel_medium="loud")
    with pytest.raises(ValueError, match="arena.robots"):
        gpu_align.Model(robots=1)
    with pytest.raises(ValueError, match="channel.volume"):
        gpu_align.Model(channel_volume=3)
    with pytest.raises(ValueError, match="colour"):
        gpu_align.Model(colour="red")
    with pytest.raises(OSError, match="no_such.toml"):
        gpu_align.Model(tmp_path / "no_such.toml")


def test_trace_and_polarisation(model):
    g = genes(1)[0]
    trace = model.trace(g, seed=2, trial=5, backend="cpu", frame=False)
    rows = model.robots * model.steps
    assert all(len(column) == rows for column in trace.values())
    assert np.all((trace["heading"] >= 0) & (trace["heading"] < 2 * np.pi))
    # The GPU's trace is the CPU's, bit for bit (the exact path: Vulkan,
    # lavapipe in CI).
    gpu = model.trace(g, seed=2, trial=5, backend="gpu", frame=False)
    for column in trace:
        np.testing.assert_array_equal(gpu[column], trace[column], err_msg=column)
    p = model.polarisation(g, trials=4, backend="cpu", frame=False)
    series = p["series"]
    assert len(series["second"]) == len(series["mean"]) == len(series["sem"])
    assert series["second"][0] == 0.0
    fitness = model.evaluate(g, first_trial=0, trials=4, backend="cpu")
    assert p["fitness"] == pytest.approx(float(np.mean(fitness.astype(np.float64))), abs=1e-6)
    # Read by a tracker of 10°: the same trials, P within N · 10° of the exact.
    coarse = model.polarisation(g, trials=4, backend="cpu", frame=False, tracking_deg=10)
    assert np.all(np.abs(coarse["series"]["mean"] - series["mean"]) <= model.robots * np.radians(10) + 1e-6)
    assert coarse["fitness"] == p["fitness"]
    with pytest.raises(ValueError, match="tracking_deg"):
        model.polarisation(g, trials=1, backend="cpu", tracking_deg=-1)


def test_two_threads_at_once_give_the_results_of_one(model):
    g = genes(40)
    alone = [model.evaluate(g, seed=s, trials=8, backend="cpu") for s in (1, 2)]
    results = {}

    def run(seed):
        results[seed] = model.evaluate(g, seed=seed, trials=8, backend="cpu")

    threads = [threading.Thread(target=run, args=(s,)) for s in (1, 2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for s, expected in zip((1, 2), alone):
        np.testing.assert_array_equal(results[s], expected)


def test_the_gil_is_released_while_it_runs(model):
    ticks = []
    done = threading.Event()

    def tick():
        while not done.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.001)

    ticker = threading.Thread(target=tick)
    ticker.start()
    start = time.monotonic()
    # 200 × 8 groups of 1500 steps on one thread: tens of milliseconds on
    # the quickest machine, so hundreds of ticks while the GIL is free.
    model.evaluate(genes(200), trials=8, backend="cpu", threads=1)
    end = time.monotonic()
    done.set()
    ticker.join()
    during = [t for t in ticks if start < t < end]
    # With the GIL held the ticker could not run at all during the call
    # (a tick or two at its edges); released, it ticks all along, however
    # quick or loaded the machine.
    assert len(during) >= 5, (len(during), end - start)


def test_ctrl_c_interrupts_a_long_evaluation():
    # 20000 × 8 groups of 150000 steps on one thread: hours of work on any
    # machine, in chunks of seconds, so Ctrl-C always comes mid-work.
    model = gpu_align.Model(steps=150000)
    big = genes(20000)
    import _thread
    import signal

    # As in a terminal: a test run started in the background (`cmd &` in a
    # script) inherits SIGINT ignored, and Python then installs no handler
    # for interrupt_main to trip.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.5, _thread.interrupt_main)
    timer.start()
    start = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            model.evaluate(big, trials=8, backend="cpu", threads=1)
    finally:
        timer.join()
        signal.signal(signal.SIGINT, previous)
    # A hang guard, not a speed test: the whole evaluation would take hours;
    # an interrupted one returns after its chunk in flight (seconds).
    assert time.monotonic() - start < 300
    # The model is still usable afterwards.
    assert model.evaluate(genes(1), trials=1, backend="cpu").shape == (1, 1)


def test_cma_es_example_runs(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "cma_es.py"), "--generations", "3", "--seed", "2",
         "--steps", "150", "--backend", "cpu", "--csv", str(tmp_path / "cma.csv")],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    lines = (tmp_path / "cma.csv").read_text().splitlines()
    assert lines[0].startswith("generation,best")
    assert len(lines) == 4
    assert "generation 2" in out


def test_trace_under_drive_has_the_cli_columns(tmp_path):
    """Under drive, with SPEC §11's options on, the trace carries the
    centre x, y and blocked, I_S, P and o_s, as the CLI's does, row for
    row; a key that changes nothing is refused."""
    options = {"sensing": "range", "sensors_proximity_m": 0.03, "speed_output": True}
    model = gpu_align.Model(arena_motion="drive", arena_steps=40, **options)
    g = np.random.default_rng(7).random(model.genes)
    trace = model.trace(g, seed=3, trial=1, backend="cpu", frame=False)
    columns = ["x", "y", "blocked", "speed"] + [f"i_s{j}" for j in range(1, 9)] + [f"p{j}" for j in range(1, 9)]
    for column in columns:
        assert len(trace[column]) == model.robots * model.steps, column
    genotype = tmp_path / "g.json"
    genotype.write_text(json.dumps({"genes": [float(x) for x in g]}))
    csv = tmp_path / "trace.csv"
    subprocess.run(
        [CLI, "trace", "--genotype", genotype, "--motion", "drive", "--steps", "40",
         "--sensing", "range", "--proximity-m", "0.03", "--speed-output",
         "--seed", "3", "--trial", "1", "--backend", "cpu", "-o", csv],
        check=True, capture_output=True,
    )
    header, *rows = csv.read_text().splitlines()
    names = header.split(",")
    # Every column but the CLI's sector, which is empty under the network's messages.
    assert set(trace) == set(names) - {"sector"}, (names, sorted(trace))
    for column in columns:
        cli = np.array([float(r.split(",")[names.index(column)]) for r in rows], dtype=np.float32)
        np.testing.assert_array_equal(cli, trace[column].astype(np.float32), err_msg=column)
    with pytest.raises(ValueError, match="arena.forward_speed.*no effect"):
        gpu_align.Model(arena_forward_speed=0.5)
