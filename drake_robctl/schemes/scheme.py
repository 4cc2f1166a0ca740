r"""What every block-scheme builder returns, and the one call that simulates it.

Every builder of :mod:`drake_robctl.schemes` assembles its figure with a
:class:`SchemeAssembly` and returns a :class:`Scheme`: the Drake diagram, the simulated
plant(s), the named blocks of the figure, the scopes, the controllers' model plants (kept
alive), and the rule that puts the scheme in its initial state.  :func:`simulate_scheme`
runs any :class:`Scheme` and returns its scopes as one :class:`Logs` value.

Scopes are ``VectorLogSink`` blocks named ``<signal>_log``; the signal name is the key of
:attr:`Scheme.scopes` and of :class:`Logs` (``logs["state"]``, or ``logs.state``).

Each block also has a title, its role in the figure ("Puma 560", "PD + gravity"): the
``title=`` of :meth:`SchemeAssembly.add`, else :func:`~drake_robctl.schemes.titles.default_title`.
The titles only reach the picture (:meth:`Scheme.svg`, a notebook shows a scheme inline),
never the simulation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydrake.systems.framework import Context, Diagram, DiagramBuilder, OutputPort, System
from pydrake.systems.primitives import VectorLogSink

from ..simulation import SimulationSettings, simulate
from ..validation import check_positive
from ..visualization.block_scheme import block_scheme_svg
from .titles import SIGNALS, TITLES_ATTRIBUTE, default_title, scheme_titles

__all__ = ["Scheme", "SchemeAssembly", "Logs", "simulate_scheme"]


@dataclass
class Scheme:
    """A built block scheme.

    Attributes
    ----------
    diagram : Diagram
        The closed loop (or the open scheme, for a controller's inside).
    plants : dict
        The simulated plant(s) by block name (``{"puma560": plant}``); empty for a scheme
        without one.
    blocks : dict
        The named blocks of the figure by role (``"trajectory"``, ``"controller"``,
        ``"observer"``, ...).
    scopes : dict
        ``signal name -> VectorLogSink``; the block of scope ``s`` is named ``s_log``.
    models : tuple
        The controllers' belief plants, referenced here so that they outlive the diagram's
        users (Drake's ``InverseDynamics`` does not keep its plant alive).
    initialize : callable or None
        ``initialize(root_context)`` puts a default context in the scheme's initial state
        (robot on the trajectory, a sampled controller's held output at its law's value, ...).
    info : dict
        What the scheme was built from and a run needs to read its logs (trajectory, gains,
        periods): never results.
    titles : dict
        ``block name -> title`` (its role in the figure) of the diagram's own blocks.
    """

    diagram: Diagram
    plants: dict[str, Any] = field(default_factory=dict)
    blocks: dict[str, System] = field(default_factory=dict)
    scopes: dict[str, VectorLogSink] = field(default_factory=dict)
    models: tuple = ()
    initialize: Callable[[Context], None] | None = None
    info: dict[str, Any] = field(default_factory=dict)
    titles: dict[str, str] = field(default_factory=dict)

    @property
    def plant(self):
        """The simulated plant, when the scheme has exactly one."""
        if len(self.plants) != 1:
            raise ValueError(f"scheme {self.diagram.get_name()!r} has {len(self.plants)} plants "
                             f"({', '.join(self.plants) or 'none'}); use scheme.plants[name]")
        return next(iter(self.plants.values()))

    def create_context(self) -> Context:
        """A root context in the scheme's initial state (:attr:`initialize` applied)."""
        context = self.diagram.CreateDefaultContext()
        if self.initialize is not None:
            self.initialize(context)
        return context

    def retitle(self, name: str, title: str) -> None:
        """Title block ``name`` ``title`` in the pictures (e.g. the trajectory a figure calls
        ``jtraj``); the diagram and its simulation are unchanged."""
        if name not in self.titles:
            raise ValueError(f"scheme {self.diagram.get_name()!r} has no block {name!r}; "
                             f"blocks: {', '.join(self.titles)}")
        self.titles[name] = title
        getattr(self.diagram, TITLES_ATTRIBUTE)[name] = title

    def svg(self, *, max_depth: int = 1, caption: str | None = None) -> str:
        """The scheme drawn as a block scheme (SVG text): blocks titled by role, lines by
        signal, nested diagrams expanded below ``max_depth``
        (:func:`~drake_robctl.visualization.block_scheme.block_scheme_dot`)."""
        return block_scheme_svg(self.diagram, max_depth=max_depth,
                                titles=scheme_titles(self.diagram), signals=SIGNALS,
                                caption=caption)

    def _repr_svg_(self) -> str:
        # A notebook cell ending in a scheme shows its picture.
        return self.svg()


class SchemeAssembly:
    """The one way builders assemble a :class:`Scheme`: named blocks, scopes, a plant.

    Blocks are added in the order the figure is drawn; :meth:`build` returns the
    :class:`Scheme` with every handle.

    Parameters
    ----------
    name : str
        Name of the diagram (the picture's title).
    builder : DiagramBuilder, optional
        An existing builder to add to (default: a new one).
    """

    def __init__(self, name: str, builder: DiagramBuilder | None = None):
        self.name = name
        self.builder = builder if builder is not None else DiagramBuilder()
        self.plants: dict[str, Any] = {}
        self.blocks: dict[str, System] = {}
        self.scopes: dict[str, VectorLogSink] = {}
        self.models: list = []
        self.titles: dict[str, str] = {}

    def add(self, role: str, system: System, *, name: str | None = None,
            title: str | None = None) -> System:
        """Add ``system`` as block ``name`` (default ``role``), reachable as ``blocks[role]``,
        titled ``title`` in the picture (default :func:`~.titles.default_title` of the name)."""
        if role in self.blocks:
            raise ValueError(f"scheme {self.name!r} already has a block {role!r}")
        block = self.builder.AddNamedSystem(name or role, system)
        self.blocks[role] = block
        self.titles[block.get_name()] = title or default_title(block.get_name())
        return block

    def add_plant(self, name: str, plant, *, title: str | None = None) -> Any:
        """Add the simulated plant ``plant`` as block ``name`` (also one of :attr:`blocks`)."""
        self.plants[name] = self.add(name, plant, title=title)
        return self.plants[name]

    def record(self, role: str, system: System, *, plant: bool = False,
               title: str | None = None) -> System:
        """Record a block that a Drake helper already added to :attr:`builder` (e.g.
        ``AddMultibodyPlant``, ``MeshcatVisualizer.AddToBuilder``) under ``role``; with
        ``plant=True`` it is also a simulated plant (keyed by its own name)."""
        if role in self.blocks:
            raise ValueError(f"scheme {self.name!r} already has a block {role!r}")
        self.blocks[role] = system
        self.titles[system.get_name()] = title or default_title(system.get_name())
        if plant:
            self.plants[system.get_name()] = system
        return system

    def keep(self, *models) -> None:
        """Keep the controllers' model plants alive with the scheme."""
        self.models.extend(models)

    def connect(self, source: OutputPort, destination) -> None:
        self.builder.Connect(source, destination)

    def scope(self, signal: str, port: OutputPort, period: float) -> VectorLogSink:
        """Log ``port`` every ``period`` s as signal ``signal`` (block ``<signal>_log``)."""
        period = check_positive("log_period", period)
        if signal in self.scopes:
            raise ValueError(f"scheme {self.name!r} already logs a signal {signal!r}")
        sink = self.builder.AddNamedSystem(f"{signal}_log", VectorLogSink(port.size(), period))
        self.builder.Connect(port, sink.get_input_port())
        self.scopes[signal] = sink
        return sink

    def build(self, *, initialize: Callable[[Context], None] | None = None,
              info: Mapping[str, Any] | None = None) -> Scheme:
        diagram = self.builder.Build()
        diagram.set_name(self.name)
        # The titles travel with the diagram, so that a scheme nested as another's block
        # (a controller drawn as its blocks) is drawn with them too.
        setattr(diagram, TITLES_ATTRIBUTE, dict(self.titles))
        return Scheme(diagram, dict(self.plants), dict(self.blocks), dict(self.scopes),
                      tuple(self.models), initialize, dict(info or {}), dict(self.titles))


@dataclass(frozen=True)
class Logs:
    """The scopes of a simulated :class:`Scheme`, time-major.

    ``logs[name]`` (or ``logs.name``) is the ``(N, n)`` array of signal ``name``;
    :meth:`time` its sample times.  :attr:`t` is the common time base when every scope
    has the same samples.

    Attributes
    ----------
    times : dict
        ``signal -> (N,)`` sample times (s).
    signals : dict
        ``signal -> (N, n)`` samples.
    context : Context
        The root context at the end of the run (final state).
    """

    times: Mapping[str, np.ndarray]
    signals: Mapping[str, np.ndarray]
    context: Context | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no signal {name!r} was logged; logged: "
                           f"{', '.join(self.signals) or 'none'}") from None

    def __getattr__(self, name: str) -> np.ndarray:
        if name.startswith("_") or name in ("times", "signals", "context"):
            raise AttributeError(name)
        try:
            return self.signals[name]
        except KeyError:
            raise AttributeError(f"no signal {name!r} was logged; logged: "
                                 f"{', '.join(self.signals) or 'none'}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.signals

    def time(self, name: str) -> np.ndarray:
        """Sample times (s) of signal ``name``."""
        return self.times[name]

    @property
    def t(self) -> np.ndarray:
        """The common sample times (s) of every scope."""
        times = list(self.times.values())
        if not times:
            raise ValueError("nothing was logged")
        first = times[0]
        if any(tt.shape != first.shape or not np.array_equal(tt, first) for tt in times[1:]):
            raise ValueError("the scopes have different sample times; use logs.time(name)")
        return first


def read_logs(scheme: Scheme, context: Context) -> Logs:
    """The scopes of ``scheme`` in root ``context`` as :class:`Logs`."""
    times, signals = {}, {}
    for name, sink in scheme.scopes.items():
        log = sink.FindLog(context)
        times[name] = log.sample_times().copy()
        signals[name] = log.data().T.copy()
    return Logs(times, signals, context)


def simulate_scheme(scheme: Scheme, duration: float, *, context: Context | None = None,
                    settings: SimulationSettings = SimulationSettings(),
                    progress=None) -> Logs:
    """Simulate ``scheme`` for ``duration`` s from its initial state and return its logs.

    Parameters
    ----------
    scheme : Scheme
    duration : float
        Simulated time (s), > 0.
    context : Context, optional
        Root context to start from (modified in place); default
        :meth:`Scheme.create_context`.
    settings : SimulationSettings
        Integrator and divergence guards (:func:`~drake_robctl.simulation.simulate`).
    progress : callable, optional
        ``progress(t, duration)`` after each checked chunk.

    Returns
    -------
    Logs

    Raises
    ------
    SimulationDivergedError
        If the run diverges (the error says when).
    """
    if context is None:
        context = scheme.create_context()
    simulator = simulate(scheme.diagram, duration, context=context, settings=settings,
                         progress=progress)
    return read_logs(scheme, simulator.get_context())
