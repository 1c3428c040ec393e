"""gpu-align's model as a batched fitness function for Python optimisers.

The simulator of ../SPEC.md (e-puck groups that align their headings by
local infrared messages, each robot a 23-neuron CTRNN of 182 genes), on the
CPU path or a GPU, called with NumPy arrays::

    import numpy as np, gpu_align
    model = gpu_align.Model(robots=4)               # the paper's defaults
    genes = np.random.default_rng(1).random((80, gpu_align.GENES))
    fitness = model.evaluate(genes, seed=1, trials=8)   # (80, 8) float32

The numbers are those of ``gpu-align evaluate`` on the same backend, bit
for bit. The simulator releases the GIL while it runs; Ctrl-C stops a long
evaluation within about a second (``KeyboardInterrupt``).
"""

from __future__ import annotations

import os
from typing import Any, Dict, Mapping, Optional, Union

import numpy as np

from . import _native

__all__ = ["GENES", "Model", "SECTIONS", "SHORTHANDS"]

#: Genes per genotype of the paper's network, each in [0, 1]; a model's
#: own length L (SPEC §11: it follows the config's network) is ``Model.genes``.
GENES: int = _native.GENES

#: The config's sections, as in ``gpu-align config``.
SECTIONS = ("arena", "channel", "sensors", "controller", "fitness", "ga")

#: Keyword shorthands: N and the command line's model flags
#: (``heading_noise`` for ``--heading-noise``), each with the key it sets.
SHORTHANDS: Dict[str, str] = {"robots": "arena.robots", **_native.FLAGS}

PathLike = Union[str, "os.PathLike[str]"]


def _dotted(name: str) -> str:
    """The config key a keyword names: see `Model`."""
    if "." in name:
        return name
    if name in SHORTHANDS:
        return SHORTHANDS[name]
    section, _, key = name.partition("_")
    if section in SECTIONS and key:
        return f"{section}.{key}"
    raise ValueError(
        f"{name}: not a config key; use section_key (one of {', '.join(SECTIONS)}, "
        f"e.g. channel_medium), a dotted name, or one of {', '.join(SHORTHANDS)}"
    )


def _genes(genes: Any, length: int) -> "tuple[np.ndarray, bool]":
    """A 2-D float array of genotypes of ``length`` genes (no copy if it
    already is one), and whether the caller gave one as a 1-D array."""
    array = np.asarray(genes)
    if array.dtype not in (np.float32, np.float64):
        if not np.issubdtype(array.dtype, np.number) or np.iscomplexobj(array):
            raise ValueError(f"genes must be numbers, not {array.dtype}")
        array = array.astype(np.float64)
    single = array.ndim == 1
    if single:
        array = array.reshape(1, -1)
    if array.ndim != 2 or array.shape[1] != length:
        raise ValueError(f"genes must have shape (P, {length}) or ({length},), not {np.shape(genes)}")
    return array, single


def _frame(columns: Mapping[str, Any], frame: Optional[bool]):
    if frame is False:
        return dict(columns)
    try:
        import pandas
    except ImportError:
        if frame:
            raise
        return dict(columns)
    return pandas.DataFrame(dict(columns))


class Model:
    """The model with a config; its evaluators live as long as it does.

    ``config`` is a TOML file's path, a dict of sections as in the TOML
    (``{"channel": {"medium": "ideal"}}``), or None for the defaults.
    Keyword overrides apply on top. A keyword names a config key as
    ``section_key``, the section being the part before the first
    underscore (``channel_medium="ideal"``, ``ga_mutation_sigma=0.05``,
    ``arena_steps=600``); ``robots`` and the CLI's model flags
    (``steps``, ``layout``, ``heading_noise``, ...: ``SHORTHANDS``) are
    shorthands; and ``**{"channel.medium": "ideal"}``
    takes the TOML's dotted names as they are. A key the config does not
    have, or a value it refuses, raises ``ValueError`` naming the key.

    ``gpu_exact`` (the CLI's ``--gpu-exact``): True, the GPU computes the
    CPU path's floats bit for bit (on Vulkan); False, the driver may fuse
    multiply-adds, faster on a GPU and equal to the CPU path to rounding.

    The GPU context is made on the first call that uses it and kept. One
    Model serves one call at a time; calls from other threads wait their
    turn (with the GIL released), and give the same numbers.
    """

    def __init__(
        self,
        config: Union[None, PathLike, Mapping[str, Mapping[str, Any]]] = None,
        *,
        gpu_exact: bool = True,
        **overrides: Any,
    ):
        if config is not None and not isinstance(config, Mapping):
            config = os.fspath(config)
        elif isinstance(config, Mapping):
            config = {section: dict(values) for section, values in config.items()}
        dotted = {_dotted(name): value for name, value in overrides.items()}
        self._native = _native.Model(config, dotted, gpu_exact)

    @property
    def robots(self) -> int:
        """Robots per group N."""
        return self._native.robots

    @property
    def genes(self) -> int:
        """L, the genes of this model's genotypes (SPEC §11)."""
        return self._native.genes

    @property
    def steps(self) -> int:
        """Trial length T in steps."""
        return self._native.steps

    def config_toml(self) -> str:
        """The resolved config, as ``gpu-align config`` prints it."""
        return self._native.config_toml()

    def describe(self, backend: str = "auto", threads: Optional[int] = None) -> str:
        """What ``backend`` runs on: the CPU's threads and SIMD, or the GPU adapter."""
        return self._native.describe(backend, threads)

    def evaluate(
        self,
        genes: Any,
        seed: int = 1,
        first_trial: int = 0,
        trials: int = 8,
        backend: str = "auto",
        threads: Optional[int] = None,
    ) -> np.ndarray:
        """F_e of each genotype on trials (seed, first_trial + e), e < trials.

        ``genes``: an array-like of shape (P, 182) with values in [0, 1], or
        one genotype of shape (182,). Returns float32 of shape (P, trials),
        or (trials,) for one 1-D genotype. The paper's GA scores generation
        g on first_trial = g * trials. ``backend``: "auto" (a real GPU if
        there is one, else the CPU path), "cpu" or "gpu"; ``threads``: CPU
        threads (default all cores). Bad shapes, NaN and values outside
        [0, 1] raise ValueError.
        """
        array, single = _genes(genes, self.genes)
        fitness = self._native.evaluate(array, seed, first_trial, trials, backend, threads)
        return fitness[0] if single else fitness

    def trace(
        self,
        genes: Any,
        seed: int = 1,
        trial: int = 0,
        backend: str = "auto",
        frame: Optional[bool] = None,
    ):
        """One trial of one genotype, a row per robot and step: the columns
        of ``gpu-align trace`` (step, robot, heading, emitted, m1..m3,
        s1..s8, in1..in3, senders, command, spread, polarisation, under
        ``channel.message = "heading"`` the latched sector 0–7, under
        ``arena.motion = "drive"`` the centre x, y and blocked, and the
        inputs of SPEC §11 where the config has them: i_s1..i_s8 under
        range sensing, p1..p8 with proximity sensors, speed with the
        speed output) as
        NumPy arrays. A pandas DataFrame when pandas is installed (or
        ``frame=True``); ``frame=False`` gives the dict of arrays."""
        array, _ = _genes(genes, self.genes)
        return _frame(self._native.trace(array, seed, trial, backend), frame)

    def polarisation(
        self,
        genes: Any,
        seed: int = 1,
        first_trial: int = 0,
        trials: int = 30,
        threshold: Optional[float] = None,
        backend: str = "auto",
        frame: Optional[bool] = None,
        tracking_deg: float = 0.0,
    ) -> Dict[str, Any]:
        """Mean polarisation P ± standard error at every simulated second
        over ``trials`` trials, as ``gpu-align polarisation`` for one N;
        ``tracking_deg`` reads the headings as a tracker of that accuracy
        would (``--tracking-deg``, SPEC §7; 0: exactly).

        Returns a dict: "series" (second, mean, sem: a DataFrame when pandas
        is installed or ``frame=True``, else a dict of arrays), "fitness"
        and "fitness_sem" (mean F_e over the same trials), and
        "negotiation_s" (the first second after which the mean stays below
        ``threshold`` radians, default π/4; None if it never does)."""
        array, _ = _genes(genes, self.genes)
        kwargs = {} if threshold is None else {"threshold": threshold}
        result = self._native.polarisation(
            array, seed, first_trial, trials, backend=backend, tracking_deg=tracking_deg, **kwargs
        )
        series = {name: result.pop(name) for name in ("second", "mean", "sem")}
        result["series"] = _frame(series, frame)
        return result
