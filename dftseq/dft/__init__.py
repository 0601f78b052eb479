"""Dynamic Field Theory core: fields (0/1/2-D), kernels, projections, two-phase Euler simulator.

Eq. (1) of the paper, tau du/dt = -u + h + S + int w(x-x') sigma(u(x')) dx', integrated with a
fixed dt. Nodes (0D fields) share one state vector; see :mod:`dftseq.dft.nodes`.
"""

from dftseq.dft.field import Field
from dftseq.dft.kernel import PERIODIC, ZERO, Gauss, Kernel, gauss_pattern
from dftseq.dft.nodes import Node
from dftseq.dft.projection import Boost, Chain, Contract, Expand, Identity, Pattern, Reorder, Smooth
from dftseq.dft.sigmoid import Sigmoid
from dftseq.dft.simulator import Simulator

__all__ = [
    "PERIODIC", "ZERO", "Boost", "Chain", "Contract", "Expand", "Field", "Gauss", "Identity",
    "Kernel", "Node", "Pattern", "Reorder", "Sigmoid", "Simulator", "Smooth", "gauss_pattern",
]
