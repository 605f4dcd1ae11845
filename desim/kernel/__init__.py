"""SimPy kernel: the Environment subclass, same-time priorities, RNG streams (nothing of vehicles)."""

from desim.kernel.env import Kernel, Priority, quantize_s
from desim.kernel.rng import RngStreams

__all__ = ["Kernel", "Priority", "RngStreams", "quantize_s"]
