"""evopt: battery capacity, motor power and payload sizing for battery-electric vehicles."""

from importlib.metadata import PackageNotFoundError, version

from .errors import InputError
from .inputs.cycles import Cycle, load_cycle_file, load_shipped, shipped_cycles
from .inputs.solvers import SolverConfig, load_solver
from .model.simulator import Simulation, Simulator, simulate
from .problem import Problem, load_problem
from .solve.result import Requirement, SizingResult, Stage
from .solve.sizer import Sizer, solve

try:
    __version__ = version("evopt")
except PackageNotFoundError:  # a source tree that was never installed
    __version__ = "unknown"

__all__ = [
    "Cycle", "InputError", "Problem", "Requirement", "Simulation", "Simulator", "Sizer", "SizingResult",
    "SolverConfig", "Stage", "load_cycle_file", "load_problem", "load_shipped", "load_solver",
    "shipped_cycles", "simulate", "solve",
]
