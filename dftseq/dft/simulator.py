"""The two-phase explicit-Euler simulator of a DFT architecture.

Each :meth:`Simulator.step` first computes the output sigma(u) of every element (fields and the
node vector), evaluates the input callbacks, and only then integrates every element with those
outputs: u += dt/tau (-u + h + S + lateral + couplings) + sqrt(dt)/tau q xi (Euler-Maruyama),
so the result never depends on the order elements or couplings were added. Noise comes from one
seeded ``np.random.Generator`` (SFC64, the fastest numpy bit generator for normals) per
simulator, drawn in the sorted order of element names.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dftseq.dft.field import Field
from dftseq.dft.kernel import Kernel
from dftseq.dft.nodes import Node, NodeGroup
from dftseq.dft.projection import Boost, Identity, Projection
from dftseq.dft.sigmoid import Sigmoid

Element = Field | Node
InputFn = Callable[[float], "np.ndarray | float"]


@dataclass
class Coupling:
    """``target`` receives ``weight * op(output(source))`` every step."""

    source: str
    target: str
    weight: float
    op: Projection


class Simulator:
    """Fields and nodes, their couplings, and the fixed-step Euler integration."""

    def __init__(self, dt: float = 1.0, seed: int | np.random.SeedSequence | None = 0) -> None:
        if dt <= 0:
            raise ValueError("dt must be > 0")
        self.dt = float(dt)
        self.time = 0.0
        self.steps = 0
        self.rng = np.random.Generator(np.random.SFC64(seed))
        self.nodes = NodeGroup()
        self.fields: dict[str, Field] = {}
        self._node_index: dict[str, Node] = {}
        self._couplings: list[Coupling] = []
        self._callbacks: dict[str, InputFn] = {}

    # -- building ---------------------------------------------------------------------------
    def _check_new(self, name: str) -> None:
        if name in self.fields or name in self._node_index:
            raise ValueError(f"element {name!r} already exists")

    def add_field(self, name: str, shape: tuple[int, ...] | int, tau: float = 10.0,
                  h: float = -5.0, sigmoid: Sigmoid | None = None, kernel: Kernel | None = None,
                  noise: float = 0.0) -> Field:
        """Add a 1D/2D field (eq. (1)); ``kernel`` gives the lateral interaction."""
        self._check_new(name)
        shape = (shape,) if isinstance(shape, int) else tuple(shape)
        f = Field(name, shape, tau, h, sigmoid or Sigmoid(), kernel, noise)
        self.fields[name] = f
        return f

    def add_node(self, name: str, tau: float = 10.0, h: float = -5.0,
                 sigmoid: Sigmoid | None = None, self_excitation: float = 0.0,
                 noise: float = 0.0) -> Node:
        """Add a 0D node to the shared node vector."""
        self._check_new(name)
        node = self.nodes.add(name, tau, h, sigmoid or Sigmoid(), self_excitation, noise)
        self._node_index[name] = node
        return node

    def element(self, name: str) -> Element:
        """The field or node handle called ``name`` (KeyError if there is none)."""
        if name in self.fields:
            return self.fields[name]
        if name in self._node_index:
            return self._node_index[name]
        raise KeyError(f"no element named {name!r}")

    def _shape(self, name: str) -> tuple[int, ...]:
        return self.element(name).shape

    def connect(self, source: str | Element, target: str | Element, weight: float = 1.0,
                op: Projection | None = None) -> None:
        """Couple ``source`` output into ``target`` input, through projection ``op``.

        Without ``op``: same shapes couple element-wise and a node drives a field homogeneously;
        a field into a node needs an explicit :class:`~dftseq.dft.projection.Contract`.
        """
        src = source if isinstance(source, str) else source.name
        dst = target if isinstance(target, str) else target.name
        s_shape, t_shape = self._shape(src), self._shape(dst)
        if op is None:
            if s_shape == t_shape:
                op = Identity()
            elif s_shape == ():
                op = Boost(t_shape)
            else:
                raise ValueError(f"connect {src!r} {s_shape} -> {dst!r} {t_shape}: "
                                 "give a projection op (e.g. Contract(mode='max'))")
        if op.out_shape(s_shape) != t_shape:
            raise ValueError(f"connect {src!r} -> {dst!r}: op maps {s_shape} to "
                             f"{op.out_shape(s_shape)}, target is {t_shape}")
        if src in self._node_index and dst in self._node_index:
            self.nodes.W[self._node_index[dst].index, self._node_index[src].index] += weight
            return
        self._couplings.append(Coupling(src, dst, float(weight), op))

    def set_input(self, name: str, value: np.ndarray | float) -> None:
        """Set the persistent external stimulus S of an element (scalar or array)."""
        if name in self._node_index:
            self.nodes.stimulus[self._node_index[name].index] = float(value)
        else:
            f = self.fields[name]
            if isinstance(value, np.ndarray) and value.shape == f.shape:
                f.stimulus = np.array(value, dtype=np.float64)  # a copy
            else:
                f.stimulus = np.broadcast_to(np.asarray(value, dtype=np.float64),
                                             f.shape).copy()

    def set_input_callback(self, name: str, fn: InputFn | None) -> None:
        """``fn(time)`` replaces the stimulus of ``name`` at the start of every step."""
        self.element(name)
        if fn is None:
            self._callbacks.pop(name, None)
        else:
            self._callbacks[name] = fn

    # -- reading ----------------------------------------------------------------------------
    def activation(self, name: str) -> np.ndarray | float:
        """Current activation u of a node (float) or field (the live array)."""
        if name in self._node_index:
            return float(self.nodes.u[self._node_index[name].index])
        return self.fields[name].u

    def output(self, name: str) -> np.ndarray | float:
        """sigma(u) as computed in phase 1 of the last step (what every coupling read)."""
        if name in self._node_index:
            return float(self.nodes.output[self._node_index[name].index])
        return self.fields[name].output

    @property
    def node_names(self) -> list[str]:
        return list(self.nodes.names)

    # -- running ----------------------------------------------------------------------------
    def reset(self) -> None:
        """All activations to resting level, stimuli cleared, time 0 (the RNG continues)."""
        self.nodes.reset()
        for f in self.fields.values():
            f.reset()
        self.time = 0.0
        self.steps = 0

    def step(self) -> None:
        """One two-phase Euler step of every element."""
        nodes = self.nodes
        # phase 1: every output from the current activations, and the stimuli
        nodes.output = nodes.compute_output()
        for f in self.fields.values():
            f.output = f.compute_output()
        for name, fn in self._callbacks.items():
            self.set_input(name, fn(self.time))
        # phase 2: inputs from those outputs, then integrate everything
        node_in = nodes.W @ nodes.output + nodes.stimulus if len(nodes) else np.zeros(0)
        field_in = {n: self._field_input(f) for n, f in self.fields.items()}
        for c in self._couplings:
            x = c.weight * c.op(self._out(c.source))
            if c.target in self._node_index:
                node_in[self._node_index[c.target].index] += float(x)
            else:
                field_in[c.target] = field_in[c.target] + x
        k = self.dt
        xi_nodes, xi_fields = self._draw_noise()
        if len(nodes):
            nodes.u = nodes.u + k / nodes.tau * (-nodes.u + nodes.h + node_in)
            if xi_nodes is not None:
                nodes.u += np.sqrt(k) / nodes.tau * nodes.noise * xi_nodes
        for n, f in self.fields.items():
            f.integrate(field_in[n], k, xi_fields.get(n))
        self.time += k
        self.steps += 1

    @staticmethod
    def _field_input(f: Field) -> np.ndarray:
        lat = f.interaction()
        if isinstance(lat, np.ndarray):
            lat += f.stimulus
            return lat
        return f.stimulus + lat

    def _out(self, name: str) -> np.ndarray:
        if name in self._node_index:
            return self.nodes.output[self._node_index[name].index]
        return self.fields[name].output

    def _draw_noise(self) -> tuple[np.ndarray | None, dict[str, np.ndarray]]:
        """Standard normals: the node vector first (sorted by name), then fields by name."""
        nodes = self.nodes
        xi_nodes = None
        if len(nodes) and np.any(nodes.noise > 0):
            order = np.argsort(np.asarray(nodes.names))
            xi_nodes = np.empty(len(nodes))
            xi_nodes[order] = self.rng.standard_normal(len(nodes))
        xi_fields = {name: self.rng.standard_normal(self.fields[name].shape)
                     for name in sorted(self.fields) if self.fields[name].noise > 0}
        return xi_nodes, xi_fields

    def run(self, n_steps: int) -> None:
        """``n_steps`` calls of :meth:`step`."""
        for _ in range(int(n_steps)):
            self.step()
